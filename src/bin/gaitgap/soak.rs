//! `gaitgap soak`: a long evaluation watched from outside. The built-in episodes are repeated into a large split,
//! `gaitgap eval` runs it (with logging by default), and every `--every` finished episodes the eval process is
//! sampled: its resident memory, its sims' memory, open file descriptors, child processes and shared-memory
//! segments. A resource that grows with the episode count is a leak; the table shows it.

use std::io::Write;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

use anyhow::{bail, Context};
use gaitgap::episodes;
use gaitgap::paths::ProjectPaths;
use gaitgap::process_stats::{children_of, segments_of, ProcessSample};
use serde::Serialize;

/// Options of `gaitgap soak`.
#[derive(clap::Args, Clone)]
pub struct SoakArgs {
    /// Robot (a folder under robots/).
    #[arg(long, default_value = "h1")]
    pub robot: String,
    /// How actions are executed (as `gaitgap eval --exec`: flash, closed-loop, vlnpe).
    #[arg(long, default_value = "flash")]
    pub exec: String,
    /// Episodes to run: the built-in episodes repeated under new ids.
    #[arg(long, default_value_t = 1000)]
    pub episodes: usize,
    /// Sample every this many finished episodes.
    #[arg(long, default_value_t = 50)]
    pub every: usize,
    /// Episodes run at once (as `gaitgap eval --workers`; default: one per core).
    #[arg(long)]
    pub workers: Option<usize>,
    /// Run without the MCAP logs (the soak logs every episode by default, as long runs do).
    #[arg(long)]
    pub no_log: bool,
    /// Output folder (new): the split, the eval's run directory `run/`, and `soak.csv`.
    #[arg(long)]
    pub out: PathBuf,
}

/// One row of `soak.csv`.
#[derive(Serialize)]
struct SoakRow {
    episodes: usize,
    elapsed_s: f64,
    #[serde(flatten)]
    sample: ProcessSample,
}

/// Finished episodes of the eval so far: the lines of its resume log, counted as they are appended (the log of a
/// long soak is megabytes; reading it whole at every poll would load the machine being measured).
#[derive(Default)]
struct FinishedCount {
    read_bytes: u64,
    lines: usize,
}

impl FinishedCount {
    fn update(&mut self, resume_log: &Path) -> usize {
        use std::io::{Read, Seek, SeekFrom};
        if let Ok(mut file) = std::fs::File::open(resume_log) {
            let mut appended = Vec::new();
            if file.seek(SeekFrom::Start(self.read_bytes)).is_ok()
                && file.read_to_end(&mut appended).is_ok()
            {
                self.read_bytes += appended.len() as u64;
                self.lines += appended.iter().filter(|&&b| b == b'\n').count();
            }
        }
        self.lines
    }
}

fn mib(bytes: u64) -> f64 {
    bytes as f64 / f64::from(1u32 << 20)
}

pub fn run(args: &SoakArgs) -> anyhow::Result<()> {
    if args.episodes == 0 || args.every == 0 {
        bail!("--episodes and --every must be at least 1");
    }
    if args.out.exists() {
        bail!(
            "{} exists: a soak starts from an empty folder (give a new --out)",
            args.out.display()
        );
    }
    std::fs::create_dir_all(&args.out)
        .with_context(|| format!("creating {}", args.out.display()))?;
    let paths = ProjectPaths::discover();
    let split = args.out.join("soak.json.gz");
    let demo = paths.scenes_dir().join("episodes").join("demo.json.gz");
    episodes::save_repeated(&demo, args.episodes, &split)?;
    let run_dir = args.out.join("run");
    let mut command = Command::new(std::env::current_exe().context("locating gaitgap")?);
    command
        .args([
            "eval",
            "--robot",
            &args.robot,
            "--exec",
            &args.exec,
            "--episodes",
        ])
        .arg(&split)
        .arg("--out")
        .arg(&run_dir);
    if let Some(workers) = args.workers {
        command.args(["--workers", &workers.to_string()]);
    }
    if !args.no_log {
        command.arg("--log");
    }
    let eval_log = args.out.join("eval.log");
    let log_file = std::fs::File::create(&eval_log)
        .with_context(|| format!("creating {}", eval_log.display()))?;
    command
        .stdout(Stdio::from(log_file.try_clone()?))
        .stderr(Stdio::from(log_file));
    // Its own process group: a Ctrl-C at the terminal reaches only the soak, which passes it on once (a second
    // signal would make the eval exit at once instead of unwinding).
    std::os::unix::process::CommandExt::process_group(&mut command, 0);
    let started = Instant::now();
    let mut child = command.spawn().context("starting gaitgap eval")?;
    let pid = child.id();
    println!(
        "soak: {} episodes of {} ({}), {} logs; sampling every {} (eval pid {pid}, output in {})",
        args.episodes,
        args.robot,
        args.exec,
        if args.no_log { "no" } else { "MCAP" },
        args.every,
        eval_log.display()
    );
    println!("| episodes | elapsed (s) | RSS (MiB) | sims | sims' RSS (MiB) | fds | /dev/shm |");
    println!("|---:|---:|---:|---:|---:|---:|---:|");
    let csv_path = args.out.join("soak.csv");
    let mut csv = std::fs::File::create(&csv_path)
        .with_context(|| format!("creating {}", csv_path.display()))?;
    writeln!(
        csv,
        "episodes,elapsed_s,rss_bytes,open_fds,children,children_rss_bytes,shm_segments"
    )?;
    let mut rows: Vec<SoakRow> = Vec::new();
    let mut sims_seen = std::collections::BTreeSet::new();
    let mut next = args.every;
    let resume_log = run_dir.join("episodes.jsonl");
    let mut finished = FinishedCount::default();
    let mut forwarded = false;
    let status = loop {
        if let Some(status) = child.try_wait()? {
            break status;
        }
        // A SIGTERM or Ctrl-C to the soak stops the eval the same way (it keeps what finished and exits 143/130).
        if let (false, Some(signal)) = (forwarded, gaitgap::bridge::interrupt::signal()) {
            gaitgap::bridge::process::send_signal(pid, signal)
                .with_context(|| format!("passing the signal on to the eval (pid {pid})"))?;
            forwarded = true;
        }
        sims_seen.extend(children_of(pid));
        // The last sample comes before the run's own end, where workers and their sims stop by design.
        if next < args.episodes && finished.update(&resume_log) >= next {
            if let Some(sample) = ProcessSample::of(pid) {
                let row = SoakRow {
                    episodes: next,
                    elapsed_s: started.elapsed().as_secs_f64(),
                    sample,
                };
                let s = &row.sample;
                println!(
                    "| {} | {:.0} | {:.0} | {} | {:.0} | {} | {} |",
                    row.episodes,
                    row.elapsed_s,
                    mib(s.rss_bytes),
                    s.children,
                    mib(s.children_rss_bytes),
                    s.open_fds,
                    s.shm_segments
                );
                writeln!(
                    csv,
                    "{},{:.1},{},{},{},{},{}",
                    row.episodes,
                    row.elapsed_s,
                    s.rss_bytes,
                    s.open_fds,
                    s.children,
                    s.children_rss_bytes,
                    s.shm_segments
                )?;
                rows.push(row);
            }
            next += args.every;
        }
        std::thread::sleep(Duration::from_millis(100));
    };
    // After the exit: nothing of the eval may be left behind.
    let sims_left: Vec<u32> = sims_seen
        .into_iter()
        .filter(|&sim| Path::new(&format!("/proc/{sim}")).exists())
        .collect();
    let segments_left = segments_of(pid).len();
    println!(
        "eval exited {status} after {:.0} s; {} of {} episodes finished; left behind: {} sims, {segments_left} \
         segments",
        started.elapsed().as_secs_f64(),
        finished.update(&resume_log),
        args.episodes,
        sims_left.len()
    );
    if let (Some(first), Some(last)) = (rows.first(), rows.last()) {
        let (a, b) = (&first.sample, &last.sample);
        println!(
            "from episode {} to {}: RSS {:+.1} MiB, sims' RSS {:+.1} MiB, fds {:+}, sims {:+}, segments {:+}",
            first.episodes,
            last.episodes,
            mib(b.rss_bytes) - mib(a.rss_bytes),
            mib(b.children_rss_bytes) - mib(a.children_rss_bytes),
            b.open_fds as i64 - a.open_fds as i64,
            b.children as i64 - a.children as i64,
            b.shm_segments as i64 - a.shm_segments as i64
        );
    }
    println!("samples in {}", csv_path.display());
    if !status.success() {
        if forwarded {
            // Not a failure of the eval: it stopped as asked, keeping what finished.
            bail!(
                "the soak was stopped: gaitgap eval ended on the signal passed on to it ({status}), with {} \
                 episodes kept in {}; its output is in {}",
                finished.update(&resume_log),
                run_dir.display(),
                eval_log.display()
            );
        }
        bail!(
            "gaitgap eval failed ({status}); its output is in {}",
            eval_log.display()
        );
    }
    if !sims_left.is_empty() || segments_left > 0 {
        bail!(
            "the eval left {} sims and {segments_left} shared-memory segments behind",
            sims_left.len()
        );
    }
    Ok(())
}
