//! One policy server over HTTP (reqwest, blocking): the multipart request, retries with backoff, and the check
//! before a run that the server is there.

use std::time::Duration;

use reqwest::blocking::{multipart, Client};

use super::error::{body_head, RemoteError};
use super::protocol::{RemoteProtocol, BODY_HEAD_BYTES};
use crate::control::DiscreteAction;

/// The longest per-request timeout accepted [s] (a day: beyond it a request is as good as never answered).
pub const MAX_TIMEOUT_S: f64 = 86_400.0;

/// Timeout of the reachability check before a run [s].
const PROBE_TIMEOUT_S: f64 = 5.0;

/// The largest reply body read from a server [bytes] (1 MiB). The protocols' replies are a few dozen bytes (a list of
/// action codes); a server that answers with more (a wrong endpoint serving files, a stream without end) ends the
/// request as [`RemoteError::ReplyTooLarge`] instead of filling memory.
pub const MAX_REPLY_BYTES: u64 = 1 << 20;

/// What one request carries besides the images.
#[derive(Clone, Debug, serde::Serialize)]
pub struct RequestMeta<'a> {
    /// True exactly on an episode's first request: the server clears its memory.
    pub reset: bool,
    /// Decision index in the episode (InternNav's `idx`; ignored by the others).
    pub idx: usize,
    /// The instruction (ignored by servers that hold their own).
    pub instruction: &'a str,
    /// Episode id (ignored by the real servers, useful in their logs).
    pub episode_id: &'a str,
}

/// A server at one URL.
#[derive(Clone, Debug)]
pub struct ServerClient {
    client: Client,
    /// The URL posted to (endpoint included).
    url: String,
    protocol: RemoteProtocol,
    timeout_s: f64,
}

/// `url` with the protocol's endpoint when it names none.
pub fn endpoint_url(url: &str, protocol: RemoteProtocol) -> Result<String, RemoteError> {
    let parsed = reqwest::Url::parse(url).map_err(|e| RemoteError::BadUrl {
        url: url.to_string(),
        message: e.to_string(),
    })?;
    if !matches!(parsed.scheme(), "http" | "https") {
        return Err(RemoteError::BadUrl {
            url: url.to_string(),
            message: format!("scheme `{}` is not http or https", parsed.scheme()),
        });
    }
    if parsed.path() == "/" || parsed.path().is_empty() {
        Ok(format!(
            "{}{}",
            url.trim_end_matches('/'),
            protocol.endpoint()
        ))
    } else {
        Ok(url.to_string())
    }
}

impl ServerClient {
    /// A client for `url` (the endpoint added when it has no path).
    pub fn new(
        url: &str,
        protocol: RemoteProtocol,
        timeout_s: f64,
    ) -> Result<ServerClient, RemoteError> {
        let url = endpoint_url(url, protocol)?;
        let client = Client::builder()
            .timeout(Duration::from_secs_f64(timeout_s))
            .build()
            .map_err(|e| RemoteError::Transport {
                url: url.clone(),
                message: e.to_string(),
            })?;
        Ok(ServerClient {
            client,
            url,
            protocol,
            timeout_s,
        })
    }

    /// The URL requests go to.
    pub fn url(&self) -> &str {
        &self.url
    }

    /// Checks that something answers HTTP at the URL, without disturbing an episode: a GET, whose status (the
    /// real servers answer 405 to it) does not matter, only that a server replied.
    pub fn probe(&self) -> Result<(), RemoteError> {
        self.client
            .get(&self.url)
            .timeout(Duration::from_secs_f64(PROBE_TIMEOUT_S.min(self.timeout_s)))
            .send()
            .map(|_| ())
            .map_err(|e| RemoteError::Unreachable {
                url: self.url.clone(),
                message: describe(&e),
            })
    }

    /// Posts one decision's request and parses the reply into a chunk.
    pub fn decide(
        &self,
        meta: &RequestMeta<'_>,
        jpeg: &[u8],
        depth_png: Option<&[u8]>,
    ) -> Result<Vec<DiscreteAction>, RemoteError> {
        let transport = |e: reqwest::Error| self.transport_error(e.is_timeout(), describe(&e));
        let json = serde_json::to_string(meta).map_err(|e| RemoteError::Transport {
            url: self.url.clone(),
            message: e.to_string(),
        })?;
        // The real clients name the file part `rgb_image` with type image/jpg; the servers read the field `image`.
        let image = multipart::Part::bytes(jpeg.to_vec())
            .file_name("rgb_image")
            .mime_str("image/jpeg")
            .map_err(transport)?;
        let mut form = multipart::Form::new()
            .part("image", image)
            .text("json", json);
        if let Some(png) = depth_png {
            let depth = multipart::Part::bytes(png.to_vec())
                .file_name("depth_image")
                .mime_str("image/png")
                .map_err(transport)?;
            form = form.part("depth", depth);
        }
        let response = self
            .client
            .post(&self.url)
            .multipart(form)
            .send()
            .map_err(transport)?;
        let status = response.status();
        let body = self.read_capped(response)?;
        if !status.is_success() {
            return Err(RemoteError::Status {
                url: self.url.clone(),
                status: status.as_u16(),
                body: body_head(&body, BODY_HEAD_BYTES),
            });
        }
        self.protocol.parse_reply(&self.url, &body)
    }
}

impl ServerClient {
    /// A request that failed on the way: a timeout (`timed_out`), or a transport fault described by `message`.
    fn transport_error(&self, timed_out: bool, message: String) -> RemoteError {
        if timed_out {
            RemoteError::Timeout {
                url: self.url.clone(),
                timeout_s: self.timeout_s,
            }
        } else {
            RemoteError::Transport {
                url: self.url.clone(),
                message,
            }
        }
    }

    /// The body of `response`, refused past [`MAX_REPLY_BYTES`]: by its announced length before reading, else once
    /// one byte more than the cap has arrived.
    fn read_capped(&self, response: reqwest::blocking::Response) -> Result<Vec<u8>, RemoteError> {
        use std::io::Read as _;
        let too_large = |size: String| RemoteError::ReplyTooLarge {
            url: self.url.clone(),
            cap_bytes: MAX_REPLY_BYTES,
            size,
        };
        if let Some(length) = response.content_length().filter(|&n| n > MAX_REPLY_BYTES) {
            return Err(too_large(format!("{length} bytes announced")));
        }
        let mut body = Vec::new();
        response
            .take(MAX_REPLY_BYTES + 1)
            .read_to_end(&mut body)
            .map_err(|e| {
                self.transport_error(
                    e.kind() == std::io::ErrorKind::TimedOut,
                    format!("reading the reply: {e}"),
                )
            })?;
        if body.len() as u64 > MAX_REPLY_BYTES {
            return Err(too_large("more".to_string()));
        }
        Ok(body)
    }
}

/// The error and its causes in one line (reqwest's own message alone says only "error sending request").
fn describe(error: &reqwest::Error) -> String {
    let mut text = error.to_string();
    let mut source = std::error::Error::source(error);
    while let Some(cause) = source {
        text.push_str(": ");
        text.push_str(&cause.to_string());
        source = cause.source();
    }
    text
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;

    #[test]
    fn a_url_without_a_path_gets_the_protocols_endpoint() {
        let s = RemoteProtocol::Streamvln;
        assert_eq!(
            endpoint_url("http://127.0.0.1:5801", s).unwrap(),
            "http://127.0.0.1:5801/eval_vln"
        );
        assert_eq!(
            endpoint_url("http://h:1/", RemoteProtocol::Internvla).unwrap(),
            "http://h:1/eval_dual"
        );
        assert_eq!(
            endpoint_url("http://h:1/custom", s).unwrap(),
            "http://h:1/custom"
        );
        assert!(endpoint_url("ftp://h", s)
            .unwrap_err()
            .to_string()
            .contains("scheme `ftp`"));
        assert!(endpoint_url("not a url", s)
            .unwrap_err()
            .to_string()
            .contains("`not a url`"));
    }

    #[test]
    fn a_refused_connection_is_unreachable_naming_the_url() {
        // Bind and drop a listener: its port is then (almost certainly) closed.
        let port = std::net::TcpListener::bind("127.0.0.1:0")
            .unwrap()
            .local_addr()
            .unwrap()
            .port();
        let url = format!("http://127.0.0.1:{port}");
        let client = ServerClient::new(&url, RemoteProtocol::Streamvln, 5.0).unwrap();
        let e = client.probe().unwrap_err().to_string();
        assert!(
            e.contains(&format!("{url}/eval_vln")) && e.contains("not reachable"),
            "{e}"
        );
    }

    /// A server streaming a reply without a length, past the cap: refused once the cap is passed, naming URL and cap.
    #[test]
    fn an_endless_reply_is_cut_at_the_cap() {
        use std::io::{BufRead, BufReader, Write};
        let listener = std::net::TcpListener::bind("127.0.0.1:0").unwrap();
        let url = format!("http://{}", listener.local_addr().unwrap());
        std::thread::spawn(move || {
            let Ok((stream, _)) = listener.accept() else {
                return;
            };
            let mut reader = BufReader::new(stream.try_clone().unwrap());
            let mut length = 0usize;
            loop {
                let mut line = String::new();
                if reader.read_line(&mut line).unwrap_or(0) == 0 || line == "\r\n" {
                    break;
                }
                if let Some(v) = line.to_ascii_lowercase().strip_prefix("content-length:") {
                    length = v.trim().parse().unwrap_or(0);
                }
            }
            let mut body = vec![0u8; length];
            let _ = std::io::Read::read_exact(&mut reader, &mut body);
            let mut stream = stream;
            // No Content-Length: the body ends when the connection closes, which it would not for a long while.
            let _ = stream.write_all(
                b"HTTP/1.1 200 OK\r\nContent-Type: application/json\r\nConnection: close\r\n\r\n",
            );
            let chunk = vec![b' '; 64 * 1024];
            for _ in 0..(4 * MAX_REPLY_BYTES / chunk.len() as u64) {
                if stream.write_all(&chunk).is_err() {
                    break;
                }
            }
        });
        let client = ServerClient::new(&url, RemoteProtocol::Streamvln, 30.0).unwrap();
        let meta = RequestMeta {
            reset: true,
            idx: 0,
            instruction: "go",
            episode_id: "1",
        };
        let e = client.decide(&meta, b"jpeg", None).unwrap_err();
        assert!(matches!(e, RemoteError::ReplyTooLarge { .. }), "{e}");
        let text = e.to_string();
        assert!(
            text.contains(&format!("{url}/eval_vln")) && text.contains("1048576 bytes"),
            "{text}"
        );
    }
}
