//! The figures of a training run: SR and SPL over PilotLoop rounds, and a PCA of the Pilot Tokens of a rollout
//! coloured by the executed action (STOP excluded), with the numbers that tell structure from collapse.

use std::path::Path;

use nalgebra::{DMatrix, SymmetricEigen};
use plotters::prelude::*;
use serde::{Deserialize, Serialize};

use super::run::StageResult;
use crate::sweep::plot::{register_font, PlotError};

fn draw_error(path: &Path) -> impl Fn(String) -> PlotError + '_ {
    move |message| PlotError::Draw {
        path: path.to_path_buf(),
        message,
    }
}

/// A plotted metric: name, colour, and its value with interval from a stage's evaluation.
type Curve = (
    &'static str,
    RGBColor,
    fn(&super::run::StageEval) -> (f64, [f64; 2]),
);

/// SR and SPL (VLN-CE, %) with 95 % intervals after each stage (0 = imitation bootstrap).
pub fn pilotloop_curve(path: &Path, stages: &[StageResult]) -> Result<(), PlotError> {
    register_font()?;
    let fail = draw_error(path);
    let points: Vec<(f64, &super::run::StageEval)> = stages
        .iter()
        .filter_map(|s| s.eval.as_ref().map(|e| (s.stage as f64, e)))
        .collect();
    let root = BitMapBackend::new(path, (720, 420)).into_drawing_area();
    root.fill(&WHITE).map_err(|e| fail(e.to_string()))?;
    let last = points.last().map_or(1.0, |p| p.0.max(1.0));
    let mut chart = ChartBuilder::on(&root)
        .caption(
            "LatentPilot on unseen scenes (flash) by PilotLoop round",
            ("sans-serif", 20),
        )
        .margin(12)
        .x_label_area_size(36)
        .y_label_area_size(48)
        .build_cartesian_2d(-0.3..last + 0.3, 0.0..100.0)
        .map_err(|e| fail(e.to_string()))?;
    chart
        .configure_mesh()
        .x_desc("round (0 = imitation bootstrap)")
        .y_desc("%")
        .x_labels(points.len().max(2))
        .draw()
        .map_err(|e| fail(e.to_string()))?;
    let series: [Curve; 2] = [
        ("SR", BLUE, |e| (e.sr, e.sr_ci95)),
        ("SPL", RED, |e| {
            (e.spl, e.spl_ci95.unwrap_or([e.spl, e.spl]))
        }),
    ];
    for (name, colour, value) in series {
        let line: Vec<(f64, f64)> = points.iter().map(|(x, e)| (*x, value(e).0)).collect();
        chart
            .draw_series(LineSeries::new(line.clone(), colour.stroke_width(2)))
            .map_err(|e| fail(e.to_string()))?
            .label(name)
            .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 18, y)], colour));
        chart
            .draw_series(points.iter().map(|(x, e)| {
                let (mid, [lo, hi]) = value(e);
                ErrorBar::new_vertical(*x, lo, mid, hi, colour.filled(), 8)
            }))
            .map_err(|e| fail(e.to_string()))?;
    }
    chart
        .configure_series_labels()
        .background_style(WHITE.mix(0.8))
        .border_style(BLACK)
        .draw()
        .map_err(|e| fail(e.to_string()))?;
    root.present().map_err(|e| fail(e.to_string()))
}

/// What the PCA of the Pilot Tokens shows.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct PilotSpread {
    /// Tokens analysed (STOP decisions excluded).
    pub tokens: usize,
    /// Share of the variance on the first two principal components.
    pub top2_share: f64,
    /// Participation ratio (Σλ)²/Σλ²: ≈ 1 when the tokens lie on one line (collapse), up to d.
    pub effective_rank: f64,
    /// Mean squared distance of a token from the mean (0: every token the same point).
    pub total_variance: f64,
    /// Share of the variance explained by the executed action (between-class over total, η²): near 0 means the
    /// tokens carry nothing about what the agent does.
    pub action_share: f64,
}

const ACTION_NAMES: [&str; 4] = ["STOP", "FORWARD", "TURN_LEFT", "TURN_RIGHT"];
const ACTION_COLOURS: [RGBColor; 4] = [
    BLACK,
    RGBColor(31, 119, 180),
    RGBColor(44, 160, 44),
    RGBColor(214, 39, 40),
];

/// The PCA of `pilot` (`width` values per row) against `actions` (rows with action 0, STOP, left out); drawn
/// to `path`.
pub fn pilot_pca(
    path: &Path,
    pilot: &[f32],
    width: usize,
    actions: &[u8],
    title: &str,
) -> Result<PilotSpread, PlotError> {
    register_font()?;
    let fail = draw_error(path);
    let rows: Vec<usize> = (0..actions.len()).filter(|&r| actions[r] != 0).collect();
    if width == 0 || rows.len() < 3 || pilot.len() != actions.len() * width {
        return Err(fail(format!(
            "{} Pilot Tokens of width {width} for {} actions: nothing to analyse",
            pilot.len() / width.max(1),
            actions.len()
        )));
    }
    let n = rows.len();
    let x = DMatrix::from_fn(n, width, |i, j| f64::from(pilot[rows[i] * width + j]));
    let mean = x.row_mean();
    let centred = DMatrix::from_fn(n, width, |i, j| x[(i, j)] - mean[j]);
    let covariance = centred.transpose() * &centred / (n as f64 - 1.0);
    let eigen = SymmetricEigen::new(covariance);
    let mut order: Vec<usize> = (0..width).collect();
    order.sort_by(|&a, &b| eigen.eigenvalues[b].total_cmp(&eigen.eigenvalues[a]));
    let values: Vec<f64> = order
        .iter()
        .map(|&i| eigen.eigenvalues[i].max(0.0))
        .collect();
    let total: f64 = values.iter().sum();
    let squares: f64 = values.iter().map(|v| v * v).sum();
    let pc = |k: usize| eigen.eigenvectors.column(order[k]).into_owned();
    let (pc1, pc2) = (pc(0), pc(1));
    let projected: Vec<(f64, f64, u8)> = (0..n)
        .map(|i| {
            let row = centred.row(i);
            (
                row.dot(&pc1.transpose()),
                row.dot(&pc2.transpose()),
                actions[rows[i]],
            )
        })
        .collect();
    // η²: between-class variance of the tokens over their total variance.
    let mut between = 0.0;
    for action in 1..4u8 {
        let members: Vec<usize> = (0..n).filter(|&i| actions[rows[i]] == action).collect();
        if members.is_empty() {
            continue;
        }
        let class_mean: Vec<f64> = (0..width)
            .map(|j| members.iter().map(|&i| centred[(i, j)]).sum::<f64>() / members.len() as f64)
            .collect();
        between += members.len() as f64 * class_mean.iter().map(|v| v * v).sum::<f64>();
    }
    let total_ss: f64 = centred.iter().map(|v| v * v).sum();
    let spread = PilotSpread {
        tokens: n,
        top2_share: if total > 0.0 {
            (values[0] + values[1]) / total
        } else {
            0.0
        },
        effective_rank: if squares > 0.0 {
            total * total / squares
        } else {
            0.0
        },
        total_variance: total,
        action_share: if total_ss > 0.0 {
            between / total_ss
        } else {
            0.0
        },
    };

    let span = |f: fn(&(f64, f64, u8)) -> f64| {
        let lo = projected.iter().map(f).fold(f64::INFINITY, f64::min);
        let hi = projected.iter().map(f).fold(f64::NEG_INFINITY, f64::max);
        let pad = ((hi - lo) * 0.05).max(1e-6);
        (lo - pad)..(hi + pad)
    };
    let root = BitMapBackend::new(path, (720, 600)).into_drawing_area();
    root.fill(&WHITE).map_err(|e| fail(e.to_string()))?;
    let caption = format!(
        "{title}: PC1+PC2 {:.0} % of variance, effective rank {:.1}, action η² {:.2}",
        100.0 * spread.top2_share,
        spread.effective_rank,
        spread.action_share
    );
    let mut chart = ChartBuilder::on(&root)
        .caption(caption, ("sans-serif", 15))
        .margin(12)
        .x_label_area_size(36)
        .y_label_area_size(48)
        .build_cartesian_2d(span(|p| p.0), span(|p| p.1))
        .map_err(|e| fail(e.to_string()))?;
    chart
        .configure_mesh()
        .x_desc("PC1")
        .y_desc("PC2")
        .draw()
        .map_err(|e| fail(e.to_string()))?;
    for action in 1..4u8 {
        let colour = ACTION_COLOURS[action as usize];
        chart
            .draw_series(
                projected
                    .iter()
                    .filter(|p| p.2 == action)
                    .map(|p| Circle::new((p.0, p.1), 2, colour.filled())),
            )
            .map_err(|e| fail(e.to_string()))?
            .label(ACTION_NAMES[action as usize])
            .legend(move |(x, y)| Circle::new((x + 8, y), 4, colour.filled()));
    }
    chart
        .configure_series_labels()
        .background_style(WHITE.mix(0.8))
        .border_style(BLACK)
        .draw()
        .map_err(|e| fail(e.to_string()))?;
    root.present().map_err(|e| fail(e.to_string()))?;
    Ok(spread)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn separated_tokens_show_structure_and_identical_ones_collapse() {
        let dir = std::env::temp_dir().join(format!("gaitgap-pca-{}", std::process::id()));
        std::fs::create_dir_all(&dir).expect("dir");
        let mut rng = crate::rng::Rng::from_seed(3);
        let actions: Vec<u8> = (0..300).map(|i| (i % 4) as u8).collect();
        // Class means far apart in two of eight dimensions, noise in all.
        let pilot: Vec<f32> = actions
            .iter()
            .flat_map(|&a| {
                let noise: Vec<f32> = (0..8).map(|_| rng.range(-0.1, 0.1) as f32).collect();
                (0..8).map(move |j| {
                    noise[j]
                        + if j == usize::from(a % 2) {
                            f32::from(a)
                        } else {
                            0.0
                        }
                })
            })
            .collect();
        let spread = pilot_pca(&dir.join("s.png"), &pilot, 8, &actions, "test").expect("pca");
        assert_eq!(spread.tokens, 225, "STOP rows are left out");
        assert!(
            spread.action_share > 0.9 && spread.top2_share > 0.9,
            "{spread:?}"
        );
        assert_eq!(
            &std::fs::read(dir.join("s.png")).expect("png")[1..4],
            b"PNG"
        );
        let same = vec![0.5f32; 300 * 8];
        let collapsed = pilot_pca(&dir.join("c.png"), &same, 8, &actions, "test").expect("pca");
        assert_eq!(collapsed.total_variance, 0.0);
        assert_eq!(collapsed.action_share, 0.0);
        let _ = std::fs::remove_dir_all(&dir);
    }
}
