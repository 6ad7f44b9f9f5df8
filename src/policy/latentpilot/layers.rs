//! The network's layers, written from candle's basic tensor ops.
//!
//! Why not candle-nn's layers: `candle_nn::LayerNorm` takes the fused `ops::layer_norm` path and
//! `ops::softmax_last_dim` is fused too; both are built without a backward pass, so every parameter upstream of
//! them silently gets no gradient. Here layer norm is mean/variance arithmetic and softmax is
//! `candle_nn::ops::softmax` (max, exp, sum, divide), which back-propagate. `tests` in `model.rs` checks that every
//! parameter receives a non-zero gradient.

use candle_core::{Module, Tensor, D};

use super::error::LatentPilotResult;
use super::params::{Init, ParamStore};

/// y = x·Wᵀ + b.
#[derive(Clone, Debug)]
pub struct Linear {
    weight_t: Tensor,
    bias: Tensor,
}

impl Linear {
    /// A `inputs → outputs` layer named `name.weight` / `name.bias`.
    pub fn new(
        params: &mut ParamStore,
        name: &str,
        inputs: usize,
        outputs: usize,
    ) -> LatentPilotResult<Linear> {
        // Stored as [in, out] so the forward pass is a plain matmul (no transpose copy per call).
        let weight_t = params.create(
            &format!("{name}.weight_t"),
            &[inputs, outputs],
            Init::FanIn(inputs),
        )?;
        let bias = params.create(&format!("{name}.bias"), &[outputs], Init::Const(0.0))?;
        Ok(Linear { weight_t, bias })
    }

    /// Applies the layer to the last dimension of `x` ([…, inputs] → […, outputs]).
    pub fn forward(&self, x: &Tensor) -> candle_core::Result<Tensor> {
        x.broadcast_matmul(&self.weight_t)?
            .broadcast_add(&self.bias)
    }
}

/// Layer normalisation over the last dimension, from basic ops (see the module note).
#[derive(Clone, Debug)]
pub struct LayerNorm {
    gain: Tensor,
    bias: Tensor,
}

/// Added to the variance (PyTorch's default).
const LAYER_NORM_EPS: f64 = 1e-5;

impl LayerNorm {
    /// A layer norm of width `width` named `name.gain` / `name.bias`.
    pub fn new(params: &mut ParamStore, name: &str, width: usize) -> LatentPilotResult<LayerNorm> {
        Ok(LayerNorm {
            gain: params.create(&format!("{name}.gain"), &[width], Init::Const(1.0))?,
            bias: params.create(&format!("{name}.bias"), &[width], Init::Const(0.0))?,
        })
    }

    /// Normalises `x` over its last dimension.
    pub fn forward(&self, x: &Tensor) -> candle_core::Result<Tensor> {
        let mean = x.mean_keepdim(D::Minus1)?;
        let centred = x.broadcast_sub(&mean)?;
        let variance = centred.sqr()?.mean_keepdim(D::Minus1)?;
        let normed = centred.broadcast_div(&(variance + LAYER_NORM_EPS)?.sqrt()?)?;
        normed.broadcast_mul(&self.gain)?.broadcast_add(&self.bias)
    }
}

/// A 3×3 convolution, stride 2, padding 1: halves each side.
#[derive(Clone, Debug)]
pub struct DownConv {
    kernel: Tensor,
    bias: Tensor,
}

impl DownConv {
    /// `inputs → outputs` channels, named `name.kernel` / `name.bias`.
    pub fn new(
        params: &mut ParamStore,
        name: &str,
        inputs: usize,
        outputs: usize,
    ) -> LatentPilotResult<DownConv> {
        Ok(DownConv {
            kernel: params.create(
                &format!("{name}.kernel"),
                &[outputs, inputs, 3, 3],
                Init::FanIn(inputs * 9),
            )?,
            bias: params.create(&format!("{name}.bias"), &[outputs, 1, 1], Init::Const(0.0))?,
        })
    }

    /// [B, C_in, H, W] → [B, C_out, H/2, W/2].
    pub fn forward(&self, x: &Tensor) -> candle_core::Result<Tensor> {
        x.conv2d(&self.kernel, 1, 2, 1, 1)?
            .broadcast_add(&self.bias)
    }
}

/// A pre-norm transformer block with causal multi-head self-attention and a GELU MLP.
#[derive(Clone, Debug)]
pub struct Block {
    norm_attention: LayerNorm,
    qkv: Linear,
    out: Linear,
    norm_mlp: LayerNorm,
    hidden: Linear,
    back: Linear,
    heads: usize,
}

impl Block {
    /// Block `index` of width `d` with `heads` heads and an MLP of `d · mlp_ratio`.
    pub fn new(
        params: &mut ParamStore,
        index: usize,
        d: usize,
        heads: usize,
        mlp_ratio: usize,
    ) -> LatentPilotResult<Block> {
        let name = |part: &str| format!("block{index}.{part}");
        Ok(Block {
            norm_attention: LayerNorm::new(params, &name("norm_attention"), d)?,
            qkv: Linear::new(params, &name("qkv"), d, 3 * d)?,
            out: Linear::new(params, &name("out"), d, d)?,
            norm_mlp: LayerNorm::new(params, &name("norm_mlp"), d)?,
            hidden: Linear::new(params, &name("hidden"), d, d * mlp_ratio)?,
            back: Linear::new(params, &name("back"), d * mlp_ratio, d)?,
            heads,
        })
    }

    /// [B, T, d] → [B, T, d]; `mask` is [T, T] with 0 where a query may look and −∞ where not.
    pub fn forward(&self, x: &Tensor, mask: &Tensor) -> candle_core::Result<Tensor> {
        let (batch, tokens, d) = x.dims3()?;
        let head_dim = d / self.heads;
        let qkv = self.qkv.forward(&self.norm_attention.forward(x)?)?;
        // [B, T, 3, H, hd] → three [B, H, T, hd].
        let qkv = qkv.reshape((batch, tokens, 3, self.heads, head_dim))?;
        let part = |i: usize| -> candle_core::Result<Tensor> {
            qkv.narrow(2, i, 1)?
                .squeeze(2)?
                .transpose(1, 2)?
                .contiguous()
        };
        let (q, k, v) = (part(0)?, part(1)?, part(2)?);
        let scores = (q.matmul(&k.t()?)? / (head_dim as f64).sqrt())?.broadcast_add(mask)?;
        let weights = candle_nn::ops::softmax(&scores, D::Minus1)?;
        let attended = weights
            .matmul(&v)?
            .transpose(1, 2)?
            .reshape((batch, tokens, d))?;
        let x = (x + self.out.forward(&attended)?)?;
        let hidden = self.hidden.forward(&self.norm_mlp.forward(&x)?)?;
        let hidden = candle_nn::Activation::GeluPytorchTanh.forward(&hidden)?;
        x + self.back.forward(&hidden)?
    }
}

/// The causal mask for `tokens` positions: 0 on and below the diagonal, −∞ above.
pub fn causal_mask(tokens: usize, device: &candle_core::Device) -> candle_core::Result<Tensor> {
    let values: Vec<f32> = (0..tokens)
        .flat_map(|q| (0..tokens).map(move |k| if k <= q { 0.0 } else { f32::NEG_INFINITY }))
        .collect();
    Tensor::from_vec(values, (tokens, tokens), device)
}
