//! The two wire protocols of real VLN model servers (`docs/remote-policies.md`): where to post, which multipart
//! fields travel, and how a reply becomes a chunk of actions.

use serde::{Deserialize, Serialize};

use super::error::{body_head, RemoteError};
use crate::control::DiscreteAction;

/// How much of a reply body a message quotes [bytes].
pub const BODY_HEAD_BYTES: usize = 200;

/// Which server protocol.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum RemoteProtocol {
    /// LatentPilot's and StreamVLN's `POST /eval_vln`: JPEG `image`, form `json`; reply `{"action": [...]}`.
    Streamvln,
    /// InternNav's (InternVLA-N1) `POST /eval_dual`: also a 16-bit depth PNG (metres × 10000); reply
    /// `{"discrete_action": [...]}`.
    Internvla,
}

impl RemoteProtocol {
    /// Name on the command line and in reports.
    pub fn as_str(self) -> &'static str {
        match self {
            RemoteProtocol::Streamvln => "streamvln",
            RemoteProtocol::Internvla => "internvla",
        }
    }

    /// The endpoint posted to when the URL has no path.
    pub fn endpoint(self) -> &'static str {
        match self {
            RemoteProtocol::Streamvln => "/eval_vln",
            RemoteProtocol::Internvla => "/eval_dual",
        }
    }

    /// Whether requests carry the depth PNG.
    pub fn sends_depth(self) -> bool {
        self == RemoteProtocol::Internvla
    }

    /// The reply's key holding the action codes.
    pub fn action_key(self) -> &'static str {
        match self {
            RemoteProtocol::Streamvln => "action",
            RemoteProtocol::Internvla => "discrete_action",
        }
    }

    /// The chunk a reply `body` from `url` stands for: the actions in order, cut at the first STOP (which is kept:
    /// it ends the episode there); an empty list is a STOP.
    pub fn parse_reply(self, url: &str, body: &[u8]) -> Result<Vec<DiscreteAction>, RemoteError> {
        let head = || body_head(body, BODY_HEAD_BYTES);
        let value: serde_json::Value =
            serde_json::from_slice(body).map_err(|e| RemoteError::NotJson {
                url: url.to_string(),
                message: e.to_string(),
                body: head(),
            })?;
        let bad = |message: String| RemoteError::BadReply {
            url: url.to_string(),
            message,
            body: head(),
        };
        let key = self.action_key();
        let Some(codes) = value.get(key) else {
            if self == RemoteProtocol::Internvla && value.get("trajectory").is_some() {
                return Err(bad(
                    "a `trajectory` reply (the dual system's local plan) is not supported yet: gaitgap executes \
                     discrete actions only; run the server so that it answers `discrete_action`"
                        .into(),
                ));
            }
            return Err(bad(format!(
                "no `{key}` key (protocol {}: the reply must be {{\"{key}\": [codes]}})",
                self.as_str()
            )));
        };
        let codes = codes
            .as_array()
            .ok_or_else(|| bad(format!("`{key}` is not a list")))?;
        let mut chunk = Vec::with_capacity(codes.len().max(1));
        for code in codes {
            let code = code
                .as_i64()
                .ok_or_else(|| bad(format!("`{key}` holds {code}, not an integer action code")))?;
            let action =
                DiscreteAction::from_code(code).ok_or_else(|| RemoteError::UnknownAction {
                    url: url.to_string(),
                    code,
                    meaning: if code == 5 { " (LOOK_DOWN)" } else { "" },
                    body: head(),
                })?;
            chunk.push(action);
            if action == DiscreteAction::Stop {
                break;
            }
        }
        if chunk.is_empty() {
            // LatentPilot cuts a chunk before its first 0, so a chunk that ends the episode arrives empty.
            chunk.push(DiscreteAction::Stop);
        }
        Ok(chunk)
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;
    use DiscreteAction::*;

    fn parse(protocol: RemoteProtocol, body: &str) -> Result<Vec<DiscreteAction>, RemoteError> {
        protocol.parse_reply("http://x", body.as_bytes())
    }

    #[test]
    fn chunks_end_at_the_first_stop_and_an_empty_chunk_is_stop() {
        let s = RemoteProtocol::Streamvln;
        assert_eq!(
            parse(s, r#"{"action": [1, 1, 2, 3]}"#).unwrap(),
            vec![Forward, Forward, TurnLeft, TurnRight]
        );
        assert_eq!(
            parse(s, r#"{"action": [1, 0, 2]}"#).unwrap(),
            vec![Forward, Stop]
        );
        assert_eq!(parse(s, r#"{"action": []}"#).unwrap(), vec![Stop]);
        assert_eq!(parse(s, r#"{"action": [0]}"#).unwrap(), vec![Stop]);
        let i = RemoteProtocol::Internvla;
        assert_eq!(
            parse(i, r#"{"discrete_action": [3, 2]}"#).unwrap(),
            vec![TurnRight, TurnLeft]
        );
    }

    #[test]
    fn faults_name_the_url_and_what_came_back() {
        let s = RemoteProtocol::Streamvln;
        let e = parse(s, "<html>Internal Server Error</html>")
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("http://x") && e.contains("not JSON") && e.contains("<html>Internal"),
            "{e}"
        );
        let e = parse(s, r#"{"action": [1, 7]}"#).unwrap_err().to_string();
        assert!(e.contains("action code 7") && e.contains("[1, 7]"), "{e}");
        let e = parse(RemoteProtocol::Internvla, r#"{"discrete_action": [5]}"#)
            .unwrap_err()
            .to_string();
        assert!(e.contains("code 5 (LOOK_DOWN)"), "{e}");
        let e = parse(
            RemoteProtocol::Internvla,
            r#"{"trajectory": [[0.1, 0.0]], "pixel_goal": null}"#,
        )
        .unwrap_err()
        .to_string();
        assert!(
            e.contains("`trajectory` reply") && e.contains("not supported"),
            "{e}"
        );
        let e = parse(s, r#"{"discrete_action": [1]}"#)
            .unwrap_err()
            .to_string();
        assert!(e.contains("no `action` key"), "{e}");
        let e = parse(s, r#"{"action": ["F"]}"#).unwrap_err().to_string();
        assert!(e.contains("not an integer"), "{e}");
        let long = format!("{{\"x\": \"{}\"", "a".repeat(400));
        let e = parse(s, &long).unwrap_err().to_string();
        assert!(e.contains('…') && !e.contains(&"a".repeat(300)), "{e}");
    }
}
