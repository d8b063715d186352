//! [`Bridge`]: a live fleet served to the Foxglove app over Foxglove's WebSocket protocol
//! (subprotocol `foxglove.websocket.v1`): `serverInfo` and `advertise` (one channel per key and
//! per scene topic, JSON with its JSON schema, as in a recording) as text, then for each
//! `subscribe` the channel's messages as binary `messageData` frames (opcode 1, subscription id
//! u32 LE, receive time u64 LE nanoseconds, the JSON). Channels are advertised as they first
//! appear, to every client connected then and later.

use std::collections::{BTreeMap, HashMap};
use std::net::SocketAddr;
use std::sync::{Arc, Mutex};

use futures_util::{SinkExt, StreamExt};
use tokio::net::{TcpListener, TcpStream};
use tokio::sync::{broadcast, mpsc};
use tokio::task::JoinHandle;
use tokio_tungstenite::tungstenite::handshake::server::{Request, Response};
use tokio_tungstenite::tungstenite::http::HeaderValue;
use tokio_tungstenite::tungstenite::Message;

use crate::digest::{Digest, Outgoing};
use crate::listen::{listen, Listening, RawSample};
use crate::RecordError;

/// The WebSocket subprotocol of Foxglove's protocol.
pub const SUBPROTOCOL: &str = "foxglove.websocket.v1";
/// Messages a slow client may fall behind by before it misses some (the app's own choice
/// of what to show; nothing is recorded here).
const CLIENT_BACKLOG: usize = 65_536;

/// How to serve.
#[derive(Debug, Clone)]
pub struct BridgeOptions {
    /// The namespace bridged.
    pub namespace: String,
    /// Where to listen (loopback by default: anyone who reaches it sees the fleet).
    pub listen: SocketAddr,
}

/// One advertised channel.
#[derive(Debug, Clone)]
struct Advert {
    id: u32,
    json: serde_json::Value,
}

/// What the fan-out hands every client.
#[derive(Debug, Clone)]
enum Fan {
    Advertise(Advert),
    Data {
        channel: u32,
        time_ns: u64,
        json: Arc<Vec<u8>>,
    },
}

#[derive(Default)]
struct Channels {
    by_topic: HashMap<String, Advert>,
}

/// A bridge running; dropping it stops serving (clients are closed).
pub struct Bridge {
    addr: SocketAddr,
    _listening: Listening,
    tasks: Vec<JoinHandle<()>>,
}

impl Drop for Bridge {
    fn drop(&mut self) {
        for t in &self.tasks {
            t.abort();
        }
    }
}

impl Bridge {
    /// Listens on `options.listen` and bridges `options.namespace` of `session`.
    pub async fn start(
        session: &zenoh::Session,
        options: &BridgeOptions,
    ) -> Result<Self, RecordError> {
        let listener =
            TcpListener::bind(options.listen)
                .await
                .map_err(|source| RecordError::Io {
                    path: options.listen.to_string(),
                    source,
                })?;
        let addr = listener.local_addr().map_err(|source| RecordError::Io {
            path: options.listen.to_string(),
            source,
        })?;
        let (raw_tx, raw_rx) = mpsc::unbounded_channel::<RawSample>();
        let listening = listen(session, &options.namespace, move |s| {
            let _ = raw_tx.send(s);
        })
        .await?;
        let (fan, _) = broadcast::channel(CLIENT_BACKLOG);
        let channels = Arc::new(Mutex::new(Channels::default()));
        let digest = Digest::new(&options.namespace, true);
        let digesting = tokio::spawn(digest_loop(digest, raw_rx, fan.clone(), channels.clone()));
        let accepting = tokio::spawn(accept_loop(listener, fan, channels));
        Ok(Self {
            addr,
            _listening: listening,
            tasks: vec![digesting, accepting],
        })
    }

    /// The address served (the port chosen when 0 was asked).
    pub fn local_addr(&self) -> SocketAddr {
        self.addr
    }
}

fn advert_json(id: u32, out: &Outgoing) -> serde_json::Value {
    let schema = out
        .schema
        .schema
        .as_ref()
        .map(|s| s.to_string())
        .unwrap_or_default();
    serde_json::json!({
        "id": id,
        "topic": out.topic,
        "encoding": "json",
        "schemaName": out.schema.name,
        "schema": schema,
        "schemaEncoding": "jsonschema",
    })
}

async fn digest_loop(
    mut digest: Digest,
    mut raw: mpsc::UnboundedReceiver<RawSample>,
    fan: broadcast::Sender<Fan>,
    channels: Arc<Mutex<Channels>>,
) {
    while let Some(s) = raw.recv().await {
        let outs = match digest.take_wire(&s.key, &s.bytes, &s.encoding, s.time_ns) {
            Ok(outs) => outs,
            Err(e) => {
                tracing::warn!("not bridged: a sample on {} does not decode: {e}", s.key);
                continue;
            }
        };
        for out in outs {
            let (id, new) = {
                let mut ch = channels.lock().unwrap_or_else(|e| e.into_inner());
                let next = ch.by_topic.len() as u32 + 1;
                match ch.by_topic.get(&out.topic) {
                    Some(a) => (a.id, None),
                    None => {
                        let a = Advert {
                            id: next,
                            json: advert_json(next, &out),
                        };
                        ch.by_topic.insert(out.topic.clone(), a.clone());
                        (next, Some(a))
                    }
                }
            };
            // No client connected is no error: the message is simply not seen.
            if let Some(a) = new {
                let _ = fan.send(Fan::Advertise(a));
            }
            let _ = fan.send(Fan::Data {
                channel: id,
                time_ns: s.time_ns,
                json: Arc::new(out.json),
            });
        }
    }
}

async fn accept_loop(
    listener: TcpListener,
    fan: broadcast::Sender<Fan>,
    channels: Arc<Mutex<Channels>>,
) {
    loop {
        let Ok((stream, peer)) = listener.accept().await else {
            continue;
        };
        // Subscribe before reading the channels, so none advertised in between is missed.
        let rx = fan.subscribe();
        let known: Vec<Advert> = {
            let ch = channels.lock().unwrap_or_else(|e| e.into_inner());
            ch.by_topic.values().cloned().collect()
        };
        tokio::spawn(async move {
            if let Err(e) = serve_client(stream, rx, known).await {
                tracing::info!("foxglove client {peer}: {e}");
            }
        });
    }
}

/// Accepts the handshake only with Foxglove's subprotocol offered, and names it in the answer.
#[allow(clippy::result_large_err)]
fn choose_subprotocol(
    req: &Request,
    mut resp: Response,
) -> Result<Response, tokio_tungstenite::tungstenite::handshake::server::ErrorResponse> {
    let offered = req
        .headers()
        .get_all("Sec-WebSocket-Protocol")
        .iter()
        .filter_map(|v| v.to_str().ok())
        .flat_map(|v| v.split(',').map(str::trim))
        .any(|p| p == SUBPROTOCOL);
    if offered {
        resp.headers_mut().insert(
            "Sec-WebSocket-Protocol",
            HeaderValue::from_static(SUBPROTOCOL),
        );
    }
    Ok(resp)
}

async fn serve_client(
    stream: TcpStream,
    mut fan: broadcast::Receiver<Fan>,
    known: Vec<Advert>,
) -> Result<(), String> {
    let ws = tokio_tungstenite::accept_hdr_async(stream, choose_subprotocol)
        .await
        .map_err(|e| e.to_string())?;
    let (mut tx, mut rx) = ws.split();
    let info = serde_json::json!({
        "op": "serverInfo",
        "name": "stinger-record",
        "capabilities": [],
        "supportedEncodings": [],
        "metadata": {},
        "sessionId": format!("{}", crate::listen::now_ns()),
    });
    let send_text = |v: serde_json::Value| Message::Text(v.to_string().into());
    tx.send(send_text(info)).await.map_err(|e| e.to_string())?;
    if !known.is_empty() {
        let mut sorted = known;
        sorted.sort_by_key(|a| a.id);
        let list: Vec<_> = sorted.into_iter().map(|a| a.json).collect();
        let msg = serde_json::json!({"op": "advertise", "channels": list});
        tx.send(send_text(msg)).await.map_err(|e| e.to_string())?;
    }
    // Subscription id per channel id, as the client chose them.
    let mut subs: BTreeMap<u32, u32> = BTreeMap::new();
    loop {
        tokio::select! {
            incoming = rx.next() => match incoming {
                Some(Ok(Message::Text(text))) => on_request(&text, &mut subs),
                Some(Ok(Message::Close(_))) | None => return Ok(()),
                Some(Ok(_)) => {}
                Some(Err(e)) => return Err(e.to_string()),
            },
            fanned = fan.recv() => match fanned {
                Ok(Fan::Advertise(a)) => {
                    let msg = serde_json::json!({"op": "advertise", "channels": [a.json]});
                    tx.send(send_text(msg)).await.map_err(|e| e.to_string())?;
                }
                Ok(Fan::Data { channel, time_ns, json }) => {
                    if let Some(sub) = subs.get(&channel) {
                        let mut frame = Vec::with_capacity(13 + json.len());
                        frame.push(1u8);
                        frame.extend_from_slice(&sub.to_le_bytes());
                        frame.extend_from_slice(&time_ns.to_le_bytes());
                        frame.extend_from_slice(&json);
                        tx.send(Message::Binary(frame.into())).await.map_err(|e| e.to_string())?;
                    }
                }
                Err(broadcast::error::RecvError::Lagged(n)) => {
                    tracing::warn!("a slow foxglove client missed {n} messages");
                }
                Err(broadcast::error::RecvError::Closed) => return Ok(()),
            },
        }
    }
}

/// A client's `subscribe` or `unsubscribe`; anything else (or bad JSON) is ignored, logged.
fn on_request(text: &str, subs: &mut BTreeMap<u32, u32>) {
    let Ok(v) = serde_json::from_str::<serde_json::Value>(text) else {
        tracing::warn!("a foxglove client sent text that is not JSON");
        return;
    };
    match v["op"].as_str() {
        Some("subscribe") => {
            for s in v["subscriptions"].as_array().into_iter().flatten() {
                if let (Some(id), Some(ch)) = (s["id"].as_u64(), s["channelId"].as_u64()) {
                    subs.insert(ch as u32, id as u32);
                }
            }
        }
        Some("unsubscribe") => {
            for id in v["subscriptionIds"].as_array().into_iter().flatten() {
                if let Some(id) = id.as_u64() {
                    subs.retain(|_, s| u64::from(*s) != id);
                }
            }
        }
        other => tracing::debug!("foxglove client op {other:?} not served"),
    }
}
