//! What can go wrong talking to a policy server. Every message names the server's URL and what came back, so an
//! episode error says which server to look at and why.

/// A failure of a remote policy.
#[derive(Debug, thiserror::Error)]
pub enum RemoteError {
    /// The URL cannot be used.
    #[error("policy URL `{url}` is not usable: {message} (give e.g. http://127.0.0.1:5801)")]
    BadUrl {
        /// The URL as given.
        url: String,
        /// Why.
        message: String,
    },
    /// A setting of the remote client is out of range.
    #[error("remote policy settings: {0}")]
    Config(String),
    /// Nothing answers at the URL (checked before a run starts).
    #[error("policy server {url} is not reachable: {message}; start the server first (e.g. `python -m gaitgap_policy.serve my_module:MyPolicy --port 5801`) or fix --policy")]
    Unreachable {
        /// The URL.
        url: String,
        /// The transport's message.
        message: String,
    },
    /// No reply within the timeout.
    #[error("policy server {url} did not answer within {timeout_s} s (--policy-timeout)")]
    Timeout {
        /// The URL.
        url: String,
        /// The timeout [s].
        timeout_s: f64,
    },
    /// The request could not be sent or the reply not read.
    #[error("policy server {url}: request failed: {message}")]
    Transport {
        /// The URL.
        url: String,
        /// The transport's message.
        message: String,
    },
    /// A reply body larger than the client reads ([`super::client::MAX_REPLY_BYTES`]).
    #[error("policy server {url} answered with a body larger than the {cap_bytes} bytes gaitgap reads ({size}); the protocols' replies are a few dozen bytes: check that --policy points at the policy endpoint")]
    ReplyTooLarge {
        /// The URL.
        url: String,
        /// The cap [bytes].
        cap_bytes: u64,
        /// What is known of its size (`5000000 bytes announced`, or `more`).
        size: String,
    },
    /// An HTTP status other than 2xx.
    #[error("policy server {url} answered HTTP {status}: {body}")]
    Status {
        /// The URL.
        url: String,
        /// HTTP status code.
        status: u16,
        /// The first 200 bytes of the body.
        body: String,
    },
    /// A body that is not JSON.
    #[error("policy server {url} answered with a body that is not JSON ({message}); it begins: {body:?}")]
    NotJson {
        /// The URL.
        url: String,
        /// The parser's message.
        message: String,
        /// The first 200 bytes of the body.
        body: String,
    },
    /// JSON without the expected shape.
    #[error("policy server {url} answered {body}: {message}")]
    BadReply {
        /// The URL.
        url: String,
        /// What is wrong.
        message: String,
        /// The first 200 bytes of the body.
        body: String,
    },
    /// An action code outside 0–3.
    #[error("policy server {url} answered action code {code}{meaning}, which gaitgap cannot execute (0 STOP, 1 FORWARD, 2 TURN_LEFT, 3 TURN_RIGHT); the reply was {body}")]
    UnknownAction {
        /// The URL.
        url: String,
        /// The code.
        code: i64,
        /// What the code means to the server, if known (` (LOOK_DOWN)`).
        meaning: &'static str,
        /// The first 200 bytes of the body.
        body: String,
    },
    /// The episode gave the policy no camera frame (a bug: the policy declares one).
    #[error("no camera frame reached the remote policy")]
    NoFrame,
    /// Encoding the image failed.
    #[error("encoding the {what} for {url} failed: {message}")]
    Encode {
        /// The URL.
        url: String,
        /// `JPEG` or `depth PNG`.
        what: &'static str,
        /// The encoder's message.
        message: String,
    },
}

/// The first `limit` bytes of `body` as text (lossy), for messages.
pub fn body_head(body: &[u8], limit: usize) -> String {
    let head = &body[..body.len().min(limit)];
    let mut text = String::from_utf8_lossy(head).into_owned();
    if body.len() > limit {
        text.push('…');
    }
    text
}
