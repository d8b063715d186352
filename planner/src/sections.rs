//! Seeded families of irregular sections.
