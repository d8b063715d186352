//! `stinger-tools`: the library behind `stingerctl`.
