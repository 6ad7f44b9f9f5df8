//! R2R-CE / RxR-CE episode files: read, check, convert to gaitgap's z-up world, write back.
//!
//! | file | concept |
//! |---|---|
//! | `format.rs` | serde structs exactly as on disk (Habitat y-up, quaternions `[x, y, z, w]`), unknown keys kept |
//! | `convert.rs` | y-up ↔ z-up positions and quaternions (exact), robot heading ↔ quaternion |
//! | `validate.rs` | per-episode checks with exact field paths |
//! | `episode.rs` | [`Episode`]: the z-up view plus the on-disk record, and the builder for generated episodes |
//! | `json.rs` | strict JSON reader with correctly rounded floats (serde_json's default parser is not) |
//! | `io.rs` | [`load`] / [`save`] of `.json` and `.json.gz` |
//! | `ground_truth.rs` | VLN-CE's `{stem}_gt.json.gz` beside an episode file: [`load_beside`], [`save_ground_truth`] |
//! | `vocab.rs` | `instruction_vocab` (`<pad>`, `<unk>`, words) and padded tokens from texts; decoding tokens |
//! | `error.rs` | [`EpisodeFileError`] (whole file), [`EpisodeIssue`] (one episode), [`GroundTruthError`] |
//!
//! ```no_run
//! # fn main() -> Result<(), gaitgap::episodes::EpisodeFileError> {
//! let loaded = gaitgap::episodes::load("data/R2R_VLNCE_v1-3/val_unseen/val_unseen.json.gz")?;
//! for issue in &loaded.rejected {
//!     eprintln!("{issue}"); // FILE: episode #3 (id 17): field `start_position`: expected 3 numbers ...
//! }
//! for episode in &loaded.episodes {
//!     println!("{} {} {:.2}", episode.id(), episode.start_position(), episode.start_yaw());
//! }
//! gaitgap::episodes::save("/tmp/copy.json.gz", &loaded.episodes, loaded.vocab.as_ref())?;
//! # Ok(())
//! # }
//! ```
//!
//! Depends only on serde, serde_json, flate2, nalgebra, thiserror and `crate::math`.

pub mod convert;
mod episode;
pub mod error;
pub mod format;
pub mod ground_truth;
mod io;
mod json;
pub mod validate;
pub mod vocab;

pub use episode::Episode;
pub use error::{
    EpisodeFileError, EpisodeIssue, FieldIssue, GeneratedEpisodeError, GroundTruthError,
    InstructionTooLong, Problem,
};
pub use format::{
    EpisodeFile, EpisodeRecord, GoalRecord, InfoRecord, InstructionRecord, InstructionVocab,
    RecordId,
};
pub use ground_truth::{
    ground_truth_path, load_beside, load_beside_for, load_ground_truth, load_ground_truth_bytes,
    save_ground_truth, GroundTruth, GroundTruthPath,
};
pub use io::{load, load_bytes, save, save_repeated, LoadedEpisodes};
pub use vocab::{build_instruction_vocab, tokenize};
