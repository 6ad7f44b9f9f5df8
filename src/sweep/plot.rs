//! PNG plots of a sweep: for each swept parameter, SR, FR and StR (VLN-PE definitions, in %) against its values, one
//! line per robot and per value of the other parameters, with 95 % Wilson intervals as error bars. Text uses the
//! DejaVu Sans font committed under `assets/fonts/` (no system fonts are read).

use std::path::{Path, PathBuf};

use plotters::prelude::*;

use super::config::parameter;
use crate::campaign::CellSummary;
use crate::metrics::RateSummary;

/// The plotting font, compiled in.
static FONT: &[u8] = include_bytes!("../../assets/fonts/DejaVuSans.ttf");

/// A plot that could not be drawn.
#[derive(Debug, thiserror::Error)]
pub enum PlotError {
    /// The font is unreadable.
    #[error("the plot font assets/fonts/DejaVuSans.ttf is not a usable font")]
    Font,
    /// Creating the folder or drawing failed.
    #[error("{path}: {message}")]
    Draw {
        /// The plot file.
        path: PathBuf,
        /// What failed.
        message: String,
    },
}

type Metric = (&'static str, fn(&CellSummary) -> RateSummary);

const METRICS: [Metric; 3] = [
    ("SR (%)", |c| c.aggregate.vln_pe.sr),
    ("FR (%)", |c| c.aggregate.fall_rate),
    ("StR (%)", |c| c.aggregate.stuck_rate),
];

/// One line: label and the cells along the parameter, sorted by its value.
type Series<'a> = (String, Vec<(f64, &'a CellSummary)>);

fn series<'a>(param: &str, cells: &'a [CellSummary]) -> Vec<Series<'a>> {
    let mut lines: Vec<Series<'a>> = Vec::new();
    for cell in cells {
        let Some(&x) = cell.values.get(param) else {
            continue;
        };
        let others: Vec<String> = cell
            .values
            .iter()
            .filter(|(name, _)| name.as_str() != param)
            .map(|(name, v)| format!("{name}={v}"))
            .collect();
        let label = std::iter::once(cell.robot.clone())
            .chain(others)
            .collect::<Vec<_>>()
            .join(", ");
        match lines.iter_mut().find(|(l, _)| *l == label) {
            Some((_, points)) => points.push((x, cell)),
            None => lines.push((label, vec![(x, cell)])),
        }
    }
    for (_, points) in &mut lines {
        points.sort_by(|a, b| a.0.total_cmp(&b.0));
    }
    lines
}

fn draw(path: &Path, param: &str, cells: &[CellSummary]) -> Result<(), Box<dyn std::error::Error>> {
    let lines = series(param, cells);
    let xs: Vec<f64> = lines
        .iter()
        .flat_map(|(_, p)| p.iter().map(|(x, _)| *x))
        .collect();
    let (lo, hi) = xs
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), x| {
            (lo.min(*x), hi.max(*x))
        });
    let span = if hi > lo { hi - lo } else { 1.0 };
    let (x0, x1) = (lo - 0.08 * span, hi + 0.08 * span);
    let unit = parameter(param).map_or("", |p| p.unit);
    let root = BitMapBackend::new(path, (1500, 500)).into_drawing_area();
    root.fill(&WHITE)?;
    let panels = root.split_evenly((1, 3));
    for (panel, (title, pick)) in panels.iter().zip(METRICS) {
        let mut chart = ChartBuilder::on(panel)
            .caption(format!("{title} vs {param}"), ("sans-serif", 22))
            .margin(12)
            .x_label_area_size(45)
            .y_label_area_size(50)
            .build_cartesian_2d(x0..x1, 0f64..105f64)?;
        chart
            .configure_mesh()
            .x_desc(format!("{param} [{unit}]"))
            .y_desc(title)
            .label_style(("sans-serif", 14))
            .draw()?;
        let n = lines.len() as f64;
        for (i, (label, points)) in lines.iter().enumerate() {
            let color = Palette99::pick(i).to_rgba();
            // Spread the series a little along x so their error bars do not hide each other.
            let dx = (i as f64 - (n - 1.0) / 2.0) * 0.012 * span;
            chart
                .draw_series(LineSeries::new(
                    points.iter().map(|(x, c)| (x + dx, 100.0 * pick(c).rate)),
                    color.stroke_width(2),
                ))?
                .label(label.clone())
                .legend(move |(x, y)| {
                    PathElement::new(vec![(x, y), (x + 20, y)], color.stroke_width(2))
                });
            chart.draw_series(points.iter().map(|(x, c)| {
                let r = pick(c);
                ErrorBar::new_vertical(
                    x + dx,
                    100.0 * r.ci95.low,
                    100.0 * r.rate,
                    100.0 * r.ci95.high,
                    color.filled(),
                    6,
                )
            }))?;
        }
        chart
            .configure_series_labels()
            .label_font(("sans-serif", 13))
            .background_style(WHITE.mix(0.85))
            .border_style(BLACK)
            .position(SeriesLabelPosition::UpperRight)
            .draw()?;
    }
    root.present()?;
    Ok(())
}

/// Makes the committed font plotters' `sans-serif` (once per process); every PNG plot calls it first.
pub fn register_font() -> Result<(), PlotError> {
    static REGISTERED: std::sync::OnceLock<bool> = std::sync::OnceLock::new();
    let registered = *REGISTERED.get_or_init(|| {
        plotters::style::register_font("sans-serif", FontStyle::Normal, FONT).is_ok()
    });
    if registered {
        Ok(())
    } else {
        Err(PlotError::Font)
    }
}

/// Writes `<dir>/<parameter>.png` for every swept parameter; returns the files.
pub fn write_plots(
    dir: &Path,
    parameters: &[String],
    cells: &[CellSummary],
) -> Result<Vec<PathBuf>, PlotError> {
    register_font()?;
    std::fs::create_dir_all(dir).map_err(|e| PlotError::Draw {
        path: dir.to_path_buf(),
        message: e.to_string(),
    })?;
    let mut written = Vec::new();
    for param in parameters {
        let path = dir.join(format!("{param}.png"));
        draw(&path, param, cells).map_err(|e| PlotError::Draw {
            path: path.clone(),
            message: e.to_string(),
        })?;
        written.push(path);
    }
    Ok(written)
}

#[cfg(test)]
mod tests {
    use std::collections::BTreeMap;

    use super::*;
    use crate::metrics::Aggregate;

    fn cell(robot: &str, friction: f64, push: f64) -> CellSummary {
        CellSummary {
            id: format!("{robot}_{friction}_{push}"),
            robot: robot.into(),
            values: BTreeMap::from([("friction".into(), friction), ("push".into(), push)]),
            runs: 0,
            ran: 0,
            errors: Default::default(),
            retried: 0,
            aggregate: Aggregate::from_episodes(&[]),
        }
    }

    #[test]
    fn one_line_per_robot_and_other_value_sorted_along_x() {
        let cells = [
            cell("h1", 1.0, 0.0),
            cell("h1", 0.5, 0.0),
            cell("h1", 1.0, 1.0),
            cell("go2", 0.5, 0.0),
        ];
        let lines = series("friction", &cells);
        let labels: Vec<&str> = lines.iter().map(|(l, _)| l.as_str()).collect();
        assert_eq!(labels, ["h1, push=0", "h1, push=1", "go2, push=0"]);
        let xs: Vec<f64> = lines[0].1.iter().map(|(x, _)| *x).collect();
        assert_eq!(xs, [0.5, 1.0]);
    }

    #[test]
    fn writes_a_png_per_parameter() {
        let dir = std::env::temp_dir().join(format!("gaitgap-plot-{}", std::process::id()));
        let cells = [
            cell("h1", 1.0, 0.0),
            cell("h1", 0.5, 0.0),
            cell("go2", 0.5, 0.0),
        ];
        let files = write_plots(&dir, &["friction".into(), "push".into()], &cells).unwrap();
        assert_eq!(files.len(), 2);
        for f in &files {
            let bytes = std::fs::read(f).unwrap();
            assert_eq!(&bytes[1..4], b"PNG");
        }
        std::fs::remove_dir_all(&dir).ok();
    }
}
