//! `stinger-agent`: the mission agent. Nothing here yet: the controller, the backends and the
//! Zenoh service arrive with their issues.
