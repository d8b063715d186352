//! `stinger-tests`: end-to-end tests live in `tests/tests/`. This library holds nothing yet.
