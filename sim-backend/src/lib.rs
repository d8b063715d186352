//! `stinger-sim`: the internal dynamics simulator. Nothing here yet: issue "The internal dynamics
//! simulator" builds it.
