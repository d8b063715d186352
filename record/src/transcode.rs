//! Payloads from one format to the other without a `serde_json::Value` in between (telemetry is
//! most of a fleet's messages): MessagePack off the wire to a recording's JSON, and back for
//! replay. Field for field: what decodes to a value decodes to the same value after.

use stinger_proto::codec::Format;

/// Why a payload was not transcoded (or a sample not digested).
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("{format} payload does not decode: {detail}")]
pub struct NotDecoded {
    /// The payload's format (`msgpack`, `json`).
    pub format: &'static str,
    /// What the decoder said.
    pub detail: String,
}

/// The format's name in errors (`msgpack`, `json`).
pub fn format_name(format: Format) -> &'static str {
    match format {
        Format::MsgPack => "msgpack",
        Format::Json => "json",
    }
}

/// A payload as JSON, field for field, without building a value tree.
pub fn to_json(bytes: &[u8], format: Format) -> Result<Vec<u8>, NotDecoded> {
    let mut json = Vec::with_capacity(bytes.len() * 2);
    let failed = |detail: String| NotDecoded {
        format: format_name(format),
        detail,
    };
    match format {
        Format::MsgPack => {
            let mut rest: &[u8] = bytes;
            let mut de = rmp_serde::Deserializer::new(&mut rest);
            let mut ser = serde_json::Serializer::new(&mut json);
            serde_transcode::transcode(&mut de, &mut ser).map_err(|e| failed(e.to_string()))?;
            drop(de);
            if !rest.is_empty() {
                return Err(failed(format!("{} bytes after the message", rest.len())));
            }
        }
        Format::Json => {
            let mut de = serde_json::Deserializer::from_slice(bytes);
            let mut ser = serde_json::Serializer::new(&mut json);
            serde_transcode::transcode(&mut de, &mut ser).map_err(|e| failed(e.to_string()))?;
            de.end().map_err(|e| failed(e.to_string()))?;
        }
    }
    Ok(json)
}

/// A recording's JSON message as MessagePack, the wire's encoding.
pub fn json_to_msgpack(json: &[u8]) -> Result<Vec<u8>, NotDecoded> {
    let failed = |detail: String| NotDecoded {
        format: "json",
        detail,
    };
    let mut out = Vec::with_capacity(json.len());
    let mut de = serde_json::Deserializer::from_slice(json);
    let mut ser = rmp_serde::Serializer::new(&mut out);
    serde_transcode::transcode(&mut de, &mut ser).map_err(|e| failed(e.to_string()))?;
    de.end().map_err(|e| failed(e.to_string()))?;
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;
    use serde_json::json;

    #[test]
    fn json_and_msgpack_round_trip_to_the_same_value() {
        let v = json!({"step": 4, "phase": "braced", "frame": {"time_s": 0.004,
            "leg_force_n": [280.5, -0.0, 1e-9]}, "faults": [], "holder": null});
        let wire = json_to_msgpack(&serde_json::to_vec(&v).unwrap()).unwrap();
        let decoded: serde_json::Value = rmp_serde::from_slice(&wire).unwrap();
        assert_eq!(decoded, v);
        let back = to_json(&wire, Format::MsgPack).unwrap();
        assert_eq!(
            serde_json::from_slice::<serde_json::Value>(&back).unwrap(),
            v
        );
        assert!(json_to_msgpack(b"{\"a\": 1} x").is_err());
        assert!(json_to_msgpack(b"{").is_err());
    }
}
