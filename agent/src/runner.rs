//! The headless lockstep mission runner (in progress).
