//! `--policy` (a built-in name or a server URL, repeated: one server per worker) and the remote client's options.

use std::sync::Arc;

use gaitgap::policy::latentpilot::{LatentPilotFactory, LatentPilotModel};
use gaitgap::policy::remote::{RemoteConfig, RemoteProtocol, ServerPool};
use gaitgap::policy::{PolicyFactory, PolicyKind};
use gaitgap::robot::{CameraConfig, CameraPreset};

/// Wire protocol of a policy server.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum ProtocolArg {
    /// LatentPilot / StreamVLN `POST /eval_vln` (JPEG image).
    Streamvln,
    /// InternNav / InternVLA-N1 `POST /eval_dual` (JPEG image + 16-bit depth PNG).
    Internvla,
}

impl ProtocolArg {
    fn protocol(self) -> RemoteProtocol {
        match self {
            ProtocolArg::Streamvln => RemoteProtocol::Streamvln,
            ProtocolArg::Internvla => RemoteProtocol::Internvla,
        }
    }
}

/// Policy options.
#[derive(clap::Args, Clone, Debug)]
pub struct PolicyArgs {
    /// Policy: `oracle`, `random`, `forward`, `latentpilot` (with --model), or a model server's URL (`http://HOST:PORT`); repeat the URL
    /// option once per server, one server per worker (each holds one episode at a time).
    #[arg(long = "policy", value_name = "NAME|URL", default_value = "oracle")]
    pub policy: Vec<String>,
    /// Protocol of the policy servers.
    #[arg(long, value_enum, default_value_t = ProtocolArg::Streamvln)]
    pub policy_protocol: ProtocolArg,
    /// Per-request timeout of a policy server [s].
    #[arg(long, default_value_t = 150.0)]
    pub policy_timeout: f64,
    /// Retries of a failed request (doubling backoff from 1 s) before the episode ends as a policy error.
    #[arg(long, default_value_t = 2)]
    pub policy_retries: u32,
    /// Camera the policy server sees: `streamvln` (640×480, 79°) or `r2r-ce` (224×224, 90°).
    #[arg(long, value_name = "PRESET", default_value = "streamvln")]
    pub policy_camera: String,
    /// A trained LatentPilot model (`.safetensors`, its `.json` configuration beside it) for `--policy
    /// latentpilot`. Repeat it for an ensemble: every model sees the frame, the action of highest mean probability
    /// is taken.
    #[arg(long, value_name = "FILE")]
    pub model: Vec<std::path::PathBuf>,
}

/// The policy, and the servers when it is remote.
pub struct PolicyChoice {
    pub kind: PolicyKind,
    pub servers: Option<Arc<ServerPool>>,
    pub factory: Option<Arc<dyn PolicyFactory>>,
}

impl PolicyArgs {
    /// Parses `--policy` and the remote options.
    pub fn choice(&self) -> anyhow::Result<PolicyChoice> {
        let urls: Vec<&String> = self.policy.iter().filter(|p| p.contains("://")).collect();
        if urls.is_empty() {
            let [name] = self.policy.as_slice() else {
                anyhow::bail!(
                    "--policy {}: give one built-in policy, or one URL per policy server",
                    self.policy.join(" --policy ")
                );
            };
            let kind = match name.as_str() {
                "oracle" => PolicyKind::Oracle,
                "random" => PolicyKind::Random,
                "forward" => PolicyKind::Forward,
                "latentpilot" => PolicyKind::Latentpilot,
                other => anyhow::bail!(
                    "--policy {other}: unknown policy; use oracle, random, forward, latentpilot or a server \
                     URL (http://HOST:PORT)"
                ),
            };
            let factory = match (kind, self.model.first()) {
                (PolicyKind::Latentpilot, Some(_)) => {
                    let members = self
                        .model
                        .iter()
                        .map(|model| LatentPilotModel::load(model).map(Arc::new))
                        .collect::<Result<Vec<_>, _>>()
                        .map_err(|e| anyhow::anyhow!("--model: {e}"))?;
                    let factory = LatentPilotFactory::ensemble(members)
                        .map_err(|e| anyhow::anyhow!("--model: {e}"))?;
                    Some(Arc::new(factory) as Arc<dyn PolicyFactory>)
                }
                (PolicyKind::Latentpilot, None) => anyhow::bail!(
                    "--policy latentpilot needs --model FILE (a .safetensors written by `gaitgap train`)"
                ),
                (_, Some(model)) => anyhow::bail!(
                    "--model {} is only for --policy latentpilot",
                    model.display()
                ),
                (_, None) => None,
            };
            return Ok(PolicyChoice {
                kind,
                servers: None,
                factory,
            });
        }
        if urls.len() != self.policy.len() {
            anyhow::bail!(
                "--policy mixes built-in names and URLs ({}); give only URLs, one per server",
                self.policy.join(", ")
            );
        }
        let preset = CameraPreset::parse(&self.policy_camera).ok_or_else(|| {
            anyhow::anyhow!(
                "--policy-camera {}: unknown preset; use streamvln or r2r-ce",
                self.policy_camera
            )
        })?;
        let config = RemoteConfig {
            camera: CameraConfig::preset(preset),
            timeout_s: self.policy_timeout,
            retries: self.policy_retries,
            ..RemoteConfig::new(
                urls.into_iter().cloned().collect(),
                self.policy_protocol.protocol(),
            )
        };
        Ok(PolicyChoice {
            kind: PolicyKind::Remote,
            servers: Some(ServerPool::new(config)?),
            factory: None,
        })
    }
}
