//! SVG writer (in progress).
