//! `stingerctl sim-mission` (in progress: the controller issue builds it).
