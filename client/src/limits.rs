//! Bounds on what Zenoh itself holds for a session: the largest message it reassembles from
//! fragments. Zenoh's default is 1 GiB, so a 400 MB query payload was reassembled whole (and
//! held) before the program could refuse it; with a cap, the transport drops the fragments past
//! it (without closing the link) and the program never sees the message.

use crate::ClientError;

/// The key of the reassembly cap in a Zenoh configuration.
pub const MAX_MESSAGE_KEY: &str = "transport/link/rx/max_message_size";

/// A robot program's cap (agent, deployment and support robots): 4 MiB, 64 times the largest
/// request it decodes (`stinger_proto::codec::MAX_REQUEST_PAYLOAD_BYTES`) and 20 times a
/// 4096-point tunnel section in JSON, the biggest message a robot receives.
pub const ROBOT_MAX_MESSAGE_BYTES: usize = 4 * 1024 * 1024;

/// A router's cap: 16 MiB. It forwards what robots and tools send each other, campaign
/// reports and plans included, so it allows more than one robot takes.
pub const ROUTER_MAX_MESSAGE_BYTES: usize = 16 * 1024 * 1024;

/// Caps the message size `config` reassembles at `bytes` unless its file set a cap of its own
/// (a site that needs more says so there). Returns true when it set the cap.
pub fn cap_message_size(config: &mut zenoh::Config, bytes: usize) -> Result<bool, ClientError> {
    let default = zenoh::Config::default().get_json(MAX_MESSAGE_KEY).ok();
    if config.get_json(MAX_MESSAGE_KEY).ok() != default {
        return Ok(false);
    }
    config
        .insert_json5(MAX_MESSAGE_KEY, &bytes.to_string())
        .map_err(|e| ClientError::Zenoh(format!("zenoh config {MAX_MESSAGE_KEY}: {e}")))?;
    Ok(true)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_default_is_capped_and_a_files_own_cap_is_kept() {
        let mut config = zenoh::Config::default();
        assert!(cap_message_size(&mut config, ROBOT_MAX_MESSAGE_BYTES).unwrap());
        assert_eq!(
            config.get_json(MAX_MESSAGE_KEY).unwrap(),
            ROBOT_MAX_MESSAGE_BYTES.to_string()
        );
        let mut own = zenoh::Config::default();
        own.insert_json5(MAX_MESSAGE_KEY, "123456").unwrap();
        assert!(!cap_message_size(&mut own, ROBOT_MAX_MESSAGE_BYTES).unwrap());
        assert_eq!(own.get_json(MAX_MESSAGE_KEY).unwrap(), "123456");
    }
}
