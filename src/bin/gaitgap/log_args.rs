//! `--log` and its options, shared by `gaitgap eval` and `gaitgap demo`.

use std::path::PathBuf;

use anyhow::Context;
use gaitgap::recorder::RecordConfig;
use gaitgap::robot::{CameraConfig, CameraPreset};

/// Episode-log options.
#[derive(clap::Args, Clone, Debug, Default)]
pub struct LogArgs {
    /// Write one MCAP file per episode under OUT/mcap/ (camera, poses, joints, events; open with `gaitgap view`).
    #[arg(long)]
    pub log: bool,
    /// Logging settings as TOML (a `RecordConfig`: rates, camera, JPEG quality, chunking); flags below override it.
    #[arg(long, value_name = "FILE")]
    pub log_config: Option<PathBuf>,
    /// Camera preset of the log: `streamvln` (640×480, 79°), `r2r-ce` (224×224, 90°) or `none` (no images).
    #[arg(long, value_name = "PRESET")]
    pub camera: Option<String>,
    /// Extra camera frames while moving [Hz of sim time] besides one per policy decision (0: none).
    #[arg(long, value_name = "HZ")]
    pub camera_hz: Option<f64>,
}

impl LogArgs {
    /// The record configuration, or `None` without `--log` (`force` logs anyway, as the demo does).
    pub fn record_config(&self, force: bool) -> anyhow::Result<Option<RecordConfig>> {
        if !(self.log || force) {
            if self.log_config.is_some() || self.camera.is_some() || self.camera_hz.is_some() {
                anyhow::bail!("--log-config, --camera and --camera-hz need --log");
            }
            return Ok(None);
        }
        let mut config = match &self.log_config {
            Some(path) => {
                let text = std::fs::read_to_string(path)
                    .with_context(|| format!("reading --log-config {}", path.display()))?;
                toml::from_str::<RecordConfig>(&text)
                    .with_context(|| format!("--log-config {}", path.display()))?
            }
            None => RecordConfig::default(),
        };
        if let Some(preset) = &self.camera {
            config.camera = match preset.as_str() {
                "none" => None,
                other => Some(CameraConfig::preset(
                    CameraPreset::parse(other).ok_or_else(|| {
                        anyhow::anyhow!(
                            "--camera {other}: unknown preset; use streamvln, r2r-ce or none"
                        )
                    })?,
                )),
            };
        }
        if let Some(hz) = self.camera_hz {
            config.camera_hz = hz;
        }
        config
            .validate()
            .map_err(|e| anyhow::anyhow!("logging settings: {e}"))?;
        Ok(Some(config))
    }
}
