//! Errors of the episode reader and writer.
//!
//! Two levels: [`EpisodeFileError`] when the file as a whole cannot be used (unreadable, not gzip, not JSON, no
//! `episodes`, none in it) and [`EpisodeIssue`] for one problem in one episode, which rejects that episode only.
//! Every message names the file, the episode (0-based index into `episodes` and its `episode_id`) and the field,
//! and ends with how to fix it.

use std::fmt;
use std::path::PathBuf;
use thiserror::Error;

/// What is wrong with one field.
#[derive(Debug, Clone, PartialEq)]
pub enum Problem {
    /// The key is absent.
    Missing,
    /// The value has the wrong JSON type.
    WrongType {
        /// What was expected, e.g. `"a number"`.
        expected: &'static str,
        /// The JSON type found, e.g. `"string"`.
        found: &'static str,
    },
    /// An array has the wrong length.
    WrongLength {
        /// Required number of items.
        expected: usize,
        /// Number of items found.
        found: usize,
        /// What the items are, e.g. `"numbers [x, y, z]"`.
        items: &'static str,
    },
    /// A number is NaN or infinite.
    NonFinite {
        /// The value.
        value: f64,
    },
    /// A quaternion's norm is further than [`super::validate::UNIT_QUATERNION_TOLERANCE`] from 1.
    NotUnitQuaternion {
        /// `|q|`.
        norm: f64,
    },
    /// A distance that must be ≥ 0 is negative.
    Negative {
        /// The value [m].
        value: f64,
    },
    /// A list that needs at least one item is empty.
    Empty {
        /// What one item is, e.g. `"goal"`.
        item: &'static str,
    },
    /// A string that must not be empty is.
    EmptyString,
    /// Anything else (the message of the JSON decoder).
    Invalid(String),
}

impl fmt::Display for Problem {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Problem::Missing => f.write_str("missing"),
            Problem::WrongType { expected, found } => write!(f, "expected {expected}, got {found}"),
            Problem::WrongLength {
                expected,
                found,
                items,
            } => write!(f, "expected {expected} {items}, got {found}"),
            Problem::NonFinite { value } => write!(f, "expected a finite number, got {value}"),
            Problem::NotUnitQuaternion { norm } => write!(
                f,
                "expected a unit quaternion (|q| within {} of 1), got |q| = {norm}",
                super::validate::UNIT_QUATERNION_TOLERANCE
            ),
            Problem::Negative { value } => write!(f, "expected a value >= 0, got {value}"),
            Problem::Empty { item } => write!(f, "expected at least one {item}, got none"),
            Problem::EmptyString => f.write_str("expected a non-empty string, got \"\""),
            Problem::Invalid(message) => f.write_str(message),
        }
    }
}

/// One problem in one field of an episode, without the file context.
#[derive(Debug, Clone, PartialEq)]
pub struct FieldIssue {
    /// Path of the field inside the episode: `start_position`, `goals[0].radius`,
    /// `instruction.instruction_tokens[4]`; `<episode>` for the episode itself.
    pub field: String,
    /// What is wrong.
    pub problem: Problem,
}

impl FieldIssue {
    /// A new issue for `field`.
    pub fn new(field: impl Into<String>, problem: Problem) -> Self {
        Self {
            field: field.into(),
            problem,
        }
    }

    /// How to fix it, in one sentence.
    pub fn fix_hint(&self) -> &'static str {
        let names = strip_indices(&self.field);
        let root = names.split('.').next().unwrap_or_default();
        let leaf = names.rsplit('.').next().unwrap_or_default();
        match (root, leaf) {
            ("<episode>", _) => "each entry of `episodes` must be an object with the R2R-CE keys",
            ("episode_id" | "trajectory_id", _) => "use a non-negative integer or a string",
            ("scene_id", _) => "use \"mp3d/<scan>/<scan>.glb\" or a gaitgap scene id",
            ("start_position", _) => "write [x, y, z] in metres, Habitat y-up frame",
            ("start_rotation", _) => "write a unit quaternion [x, y, z, w] (scalar last), Habitat y-up frame; normalise it",
            ("info", _) => "write \"info\": {\"geodesic_distance\": <shortest path length start to goal, metres, >= 0>}",
            ("goals", "radius") => "write the success radius in metres, >= 0 (R2R-CE uses 3.0)",
            ("goals", "position") => "write the goal position [x, y, z] in metres, Habitat y-up frame",
            ("goals", _) => "write at least one goal {\"position\": [x, y, z], \"radius\": 3.0}",
            ("reference_path", _) => "write a list of [x, y, z] points in metres, Habitat y-up frame",
            ("instruction", "instruction_text") => "write the instruction as a string",
            ("instruction", "instruction_tokens") => {
                "write a list of non-negative integer indices into instruction_vocab.word_list (or omit the key)"
            }
            ("instruction", _) => {
                "write \"instruction\": {\"instruction_text\": \"...\", \"instruction_tokens\": [0, ...]}"
            }
            _ => "compare the episode with the R2R-CE layout in docs/episodes.md",
        }
    }
}

/// `goals[0].position[1]` → `goals.position`.
fn strip_indices(field: &str) -> String {
    let mut names = String::with_capacity(field.len());
    let mut depth = 0_usize;
    for c in field.chars() {
        match c {
            '[' => depth += 1,
            ']' => depth = depth.saturating_sub(1),
            _ if depth == 0 => names.push(c),
            _ => {}
        }
    }
    names
}

impl fmt::Display for FieldIssue {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "field `{}`: {} (fix: {})",
            self.field,
            self.problem,
            self.fix_hint()
        )
    }
}

/// One problem in one episode of one file; the episode is rejected, the others still load.
///
/// Display: ``FILE: episode #3 (id 17): field `start_position`: expected 3 numbers [x, y, z], got 2 (fix: ...)``
#[derive(Debug, Clone, PartialEq)]
pub struct EpisodeIssue {
    /// The file.
    pub file: PathBuf,
    /// 0-based index into the file's `episodes` array.
    pub index: usize,
    /// The episode's `episode_id` as text, if it could be read.
    pub episode_id: Option<String>,
    /// What is wrong, and where.
    pub issue: FieldIssue,
}

impl fmt::Display for EpisodeIssue {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}: episode #{} ", self.file.display(), self.index)?;
        match &self.episode_id {
            Some(id) => write!(f, "(id {id})")?,
            None => f.write_str("(no valid episode_id)")?,
        }
        write!(f, ": {}", self.issue)
    }
}

impl std::error::Error for EpisodeIssue {}

/// A generated episode ([`super::Episode::new_generated`]) that would not make a valid file.
#[derive(Debug, Clone, PartialEq, Error)]
#[error("generated episode {episode_id}: {}", join(.issues))]
pub struct GeneratedEpisodeError {
    /// The id given to the builder.
    pub episode_id: u64,
    /// Every problem found.
    pub issues: Vec<FieldIssue>,
}

fn join(issues: &[FieldIssue]) -> String {
    issues
        .iter()
        .map(ToString::to_string)
        .collect::<Vec<_>>()
        .join("; ")
}

/// An instruction with more words than an R2R-CE token list holds ([`super::build_instruction_vocab`]).
#[derive(Debug, Clone, PartialEq, Eq, Error)]
#[error(
    "instruction #{index} has {words} words, more than the {max} tokens an R2R-CE `instruction_tokens` list holds; \
     shorten the instruction"
)]
pub struct InstructionTooLong {
    /// 0-based index of the text among those given.
    pub index: usize,
    /// Its number of words.
    pub words: usize,
    /// The padded token length ([`super::vocab::INSTRUCTION_TOKENS_LEN`]).
    pub max: usize,
}

/// The file as a whole cannot be read or written.
#[derive(Debug, Error)]
pub enum EpisodeFileError {
    /// Reading or writing failed.
    #[error("{}: cannot {action}: {source}", path.display())]
    Io {
        /// The file.
        path: PathBuf,
        /// `"read"` or `"write"`.
        action: &'static str,
        /// The OS error.
        source: std::io::Error,
    },
    /// The name ends in `.gz` but the bytes do not start with the gzip magic `1f 8b`.
    #[error(
        "{}: named .gz but is not gzip (first bytes {first_bytes}); compress it with `gzip` or rename it to .json",
        path.display()
    )]
    NotGzip {
        /// The file.
        path: PathBuf,
        /// The first bytes, in hex.
        first_bytes: String,
    },
    /// The gzip stream is corrupt or truncated.
    #[error("{}: gzip data is corrupt or truncated: {source}; re-download or re-create the file", path.display())]
    Gzip {
        /// The file.
        path: PathBuf,
        /// The decoder's error.
        source: std::io::Error,
    },
    /// The file, or its decompressed text, is larger than an episode file is allowed to be (a gzip bomb, or a
    /// file that should be split).
    #[error(
        "{}: {what} is larger than {limit_bytes} bytes, the most gaitgap reads from one episode file; split \
         the episodes over several files",
        path.display()
    )]
    TooLarge {
        /// The file.
        path: PathBuf,
        /// What grew too large: the file or its decompressed text.
        what: &'static str,
        /// The limit in bytes.
        limit_bytes: u64,
    },
    /// The file (after decompression) has no content.
    #[error("{}: the file is empty; expected {{\"episodes\": [...]}}", path.display())]
    EmptyFile {
        /// The file.
        path: PathBuf,
    },
    /// The content is not JSON.
    #[error("{}: not JSON: {message} at line {line}, column {column}{hint}", path.display())]
    NotJson {
        /// The file.
        path: PathBuf,
        /// The decoder's message.
        message: String,
        /// 1-based line.
        line: usize,
        /// 1-based column.
        column: usize,
        /// An extra explanation (e.g. about Python's `NaN`), starting with `"; "`, or empty.
        hint: String,
    },
    /// The top level is not an object with an `episodes` array.
    #[error(
        "{}: {what}; expected a top-level object {{\"episodes\": [...], \"instruction_vocab\": {{...}}}}",
        path.display()
    )]
    NoEpisodesArray {
        /// The file.
        path: PathBuf,
        /// What was found instead.
        what: String,
    },
    /// `episodes` is an empty list (on read or on write).
    #[error("{}: `episodes` is empty; an episode file needs at least one episode", path.display())]
    NoEpisodes {
        /// The file.
        path: PathBuf,
    },
    /// `instruction_vocab` is present but malformed.
    #[error(
        "{}: field `instruction_vocab`: {message} (fix: write {{\"word_list\": [\"word\", ...]}} or remove the key)",
        path.display()
    )]
    BadVocab {
        /// The file.
        path: PathBuf,
        /// What is wrong.
        message: String,
    },
    /// The output name ends in neither `.json` nor `.json.gz`.
    #[error("{}: cannot tell the format from the name; use a name ending in .json or .json.gz", path.display())]
    UnknownExtension {
        /// The file.
        path: PathBuf,
    },
    /// An episode to be written is invalid (only from hand-built records).
    #[error("not written: {0}")]
    InvalidEpisode(Box<EpisodeIssue>),
    /// Encoding JSON failed.
    #[error("{}: cannot encode JSON: {source}", path.display())]
    Encode {
        /// The file.
        path: PathBuf,
        /// The encoder's error.
        source: serde_json::Error,
    },
}

/// A ground-truth file (`{stem}_gt.json.gz`, see [`super::ground_truth`]) cannot be read or written.
#[derive(Debug, Error)]
pub enum GroundTruthError {
    /// Reading, decompressing, parsing or writing the file failed.
    #[error(transparent)]
    File(#[from] EpisodeFileError),
    /// The episode file's name ends in neither `.json` nor `.json.gz`, so the ground truth's name is unknown.
    #[error(
        "{}: cannot tell the ground-truth file's name (`<stem>_gt.json.gz`) from this name; name the episode file \
         <stem>.json.gz or <stem>.json",
        path.display()
    )]
    UnknownEpisodeFileName {
        /// The episode file.
        path: PathBuf,
    },
    /// A ground-truth file to write is not named `.json.gz` (VLN-CE opens it with gzip).
    #[error("{}: a ground-truth file is gzip; use a name ending in _gt.json.gz", path.display())]
    NotJsonGz {
        /// The file.
        path: PathBuf,
    },
    /// The top level is not an object of episodes.
    #[error(
        "{}: the top level is {found}; expected an object {{\"<episode_id>\": {{\"locations\": [[x, y, z], ...], \
         \"actions\": [...], \"forward_steps\": n}}}}",
        path.display()
    )]
    NotAnObject {
        /// The file.
        path: PathBuf,
        /// The JSON type found.
        found: &'static str,
    },
    /// One episode's entry is malformed.
    #[error(
        "{}: episode {episode_id}: field `{field}`: {problem} (fix: {})",
        path.display(),
        ground_truth_fix_hint(field)
    )]
    BadEpisode {
        /// The file.
        path: PathBuf,
        /// The episode's key in the file.
        episode_id: String,
        /// Path of the field inside the episode's entry: `locations[3][1]`, `actions[0]`; `<episode>` for the entry.
        field: String,
        /// What is wrong.
        problem: Problem,
    },
    /// Two episodes to write have the same id.
    #[error("{}: episode id {episode_id} is given twice; ids must be unique within a split", path.display())]
    DuplicateEpisode {
        /// The file.
        path: PathBuf,
        /// The repeated id.
        episode_id: String,
    },
}

/// How to fix a field of a ground-truth entry, in one sentence.
fn ground_truth_fix_hint(field: &str) -> &'static str {
    match strip_indices(field).as_str() {
        "locations" => "write \"locations\": [[x, y, z], ...] in metres, Habitat y-up frame, the start first",
        "actions" => "write \"actions\" as VLN codes 0 STOP, 1 FORWARD, 2 TURN_LEFT, 3 TURN_RIGHT",
        "forward_steps" => "write the number of FORWARD actions as an integer >= 0, or omit the key",
        _ => "each value must be an object {\"locations\": [[x, y, z], ...], \"actions\": [...]}; see docs/episodes.md",
    }
}
