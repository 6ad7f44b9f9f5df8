//! The model's parameters by name, created from a seed (candle's own CPU initialisers draw from an unseeded
//! thread RNG, so a seed could not make a run repeatable) and saved or loaded as safetensors.

use std::collections::{BTreeMap, HashMap};
use std::path::Path;

use candle_core::{DType, Device, Tensor, Var};

use super::error::{LatentPilotError, LatentPilotResult};
use crate::rng::Rng;

/// How a parameter starts.
#[derive(Clone, Copy, Debug)]
pub enum Init {
    /// Every value `v`.
    Const(f32),
    /// Uniform in ±1/√fan_in (PyTorch's default for linear and convolution weights).
    FanIn(usize),
    /// Normal(0, σ) (embeddings), drawn by Box–Muller from the seeded stream.
    Normal(f32),
}

/// Named trainable tensors in a stable (sorted) order.
#[derive(Debug)]
pub struct ParamStore {
    vars: BTreeMap<String, Var>,
    rng: Rng,
    device: Device,
}

impl ParamStore {
    /// An empty store drawing initial values from `seed`.
    pub fn new(seed: u64, device: Device) -> ParamStore {
        ParamStore {
            vars: BTreeMap::new(),
            rng: Rng::from_seed(seed),
            device,
        }
    }

    /// The device tensors live on.
    pub fn device(&self) -> &Device {
        &self.device
    }

    /// Creates the parameter `name` of `shape`. Values depend only on the seed and the order of creation.
    pub fn create(&mut self, name: &str, shape: &[usize], init: Init) -> LatentPilotResult<Tensor> {
        if self.vars.contains_key(name) {
            return Err(LatentPilotError::Input(format!(
                "parameter `{name}` created twice (a bug in the model code)"
            )));
        }
        let count: usize = shape.iter().product();
        let values: Vec<f32> = match init {
            Init::Const(v) => vec![v; count],
            Init::FanIn(fan_in) => {
                let bound = 1.0 / (fan_in.max(1) as f64).sqrt();
                (0..count)
                    .map(|_| self.rng.range(-bound, bound) as f32)
                    .collect()
            }
            Init::Normal(sigma) => (0..count)
                .map(|_| {
                    let u1 = self.rng.unit().max(1e-12);
                    let u2 = self.rng.unit();
                    let z = (-2.0 * u1.ln()).sqrt() * (std::f64::consts::TAU * u2).cos();
                    (z * f64::from(sigma)) as f32
                })
                .collect(),
        };
        let tensor = Tensor::from_vec(values, shape, &self.device)?;
        let var = Var::from_tensor(&tensor)?;
        let handle = var.as_tensor().clone();
        self.vars.insert(name.to_string(), var);
        Ok(handle)
    }

    /// Every parameter, by name.
    pub fn vars(&self) -> &BTreeMap<String, Var> {
        &self.vars
    }

    /// Number of scalar parameters.
    pub fn count(&self) -> usize {
        self.vars.values().map(|v| v.elem_count()).sum()
    }

    /// Writes every parameter to `path` (safetensors).
    pub fn save(&self, path: &Path) -> LatentPilotResult<()> {
        let tensors: HashMap<String, Tensor> = self
            .vars
            .iter()
            .map(|(name, var)| (name.clone(), var.as_tensor().clone()))
            .collect();
        candle_core::safetensors::save(&tensors, path).map_err(|e| io_or_tensor(path, e))
    }

    /// Sets every parameter from `path`: the file must hold exactly these names with these shapes.
    pub fn load(&self, path: &Path) -> LatentPilotResult<()> {
        let loaded = candle_core::safetensors::load(path, &self.device)
            .map_err(|e| io_or_tensor(path, e))?;
        let mismatch = |message: String| LatentPilotError::Config {
            path: path.to_path_buf(),
            message,
        };
        for (name, var) in &self.vars {
            let tensor = loaded.get(name).ok_or_else(|| {
                mismatch(format!(
                    "has no tensor `{name}`: the weights do not match the configuration beside them"
                ))
            })?;
            if tensor.dims() != var.dims() || tensor.dtype() != DType::F32 {
                return Err(mismatch(format!(
                    "tensor `{name}` is {:?} {:?}, the configuration needs f32 {:?}",
                    tensor.dtype(),
                    tensor.dims(),
                    var.dims()
                )));
            }
            var.set(tensor)?;
        }
        if let Some(extra) = loaded.keys().find(|k| !self.vars.contains_key(*k)) {
            return Err(mismatch(format!(
                "holds tensor `{extra}`, which the configuration beside it has no place for"
            )));
        }
        Ok(())
    }
}

/// An I/O failure inside candle's safetensors code as [`LatentPilotError::Io`], with the path.
pub fn io_or_tensor(path: &Path, error: candle_core::Error) -> LatentPilotError {
    match error {
        candle_core::Error::Io(source) => LatentPilotError::Io {
            path: path.to_path_buf(),
            source,
        },
        candle_core::Error::WithBacktrace { inner, .. } => io_or_tensor(path, *inner),
        other => LatentPilotError::Config {
            path: path.to_path_buf(),
            message: format!("not a readable safetensors file: {other}"),
        },
    }
}
