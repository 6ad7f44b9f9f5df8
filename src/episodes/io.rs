//! Reading and writing episode files: `.json`, or `.json.gz` (gzip).
//!
//! Reading picks gzip by the magic bytes `1f 8b` (so a gzip file named `.json` still reads); a name ending in
//! `.gz` whose bytes are not gzip is an error. Writing picks the format by the name (`.json` or `.json.gz`) and is
//! deterministic: compact JSON with one trailing newline, keys in struct order then the kept unknown keys
//! (`serde_json` map order), and gzip with a fixed header (mtime 0, no file name, OS byte 255), so the same
//! episodes give the same bytes. Reading uses [`super::json`] so that floats read back bit-exactly.

use std::collections::BTreeMap;
use std::fs;
use std::io::{Read, Write};
use std::path::{Path, PathBuf};

use flate2::read::MultiGzDecoder;
use flate2::{Compression, GzBuilder};
use serde::Serialize;
use serde_json::value::RawValue;
use serde_json::Value;

use super::episode::Episode;
use super::error::{EpisodeFileError, EpisodeIssue};
use super::format::{EpisodeRecord, InstructionVocab};
use super::json::{self, JsonSyntaxError};
use super::validate::{check_record, episode_id_text, json_type, parse_episode};

const GZIP_MAGIC: [u8; 2] = [0x1f, 0x8b];

/// The most bytes of JSON text read from one episode file, compressed or not: 1 GiB, several times RxR-CE's
/// training split. It bounds what a hostile gzip stream (a "bomb") can make the reader allocate.
pub const MAX_EPISODE_TEXT_BYTES: u64 = 1 << 30;

/// The valid episodes of a file, the problems of the rejected ones, and the vocabulary.
#[derive(Debug, Clone, PartialEq)]
pub struct LoadedEpisodes {
    /// The file read.
    pub path: PathBuf,
    /// Valid episodes, in file order.
    pub episodes: Vec<Episode>,
    /// One entry per problem of each rejected episode (an episode can have several), in file order.
    pub rejected: Vec<EpisodeIssue>,
    /// `instruction_vocab`, if the file has one.
    pub vocab: Option<InstructionVocab>,
}

impl LoadedEpisodes {
    /// Number of episodes rejected (not of problems).
    pub fn rejected_episode_count(&self) -> usize {
        let mut indices: Vec<usize> = self.rejected.iter().map(|issue| issue.index).collect();
        indices.dedup();
        indices.len()
    }
}

/// Read an episode file. File-level problems are an `Err`; a bad episode lands in
/// [`LoadedEpisodes::rejected`] and the others still load.
pub fn load(path: impl AsRef<Path>) -> Result<LoadedEpisodes, EpisodeFileError> {
    let path = path.as_ref();
    let bytes = read_bytes(path)?;
    load_bytes(path, bytes)
}

/// [`load`] of a file's bytes (gzip or not): `path` names the file in messages, and its `.gz` suffix is checked
/// as [`load`] does. The entry point of the fuzz target and the property tests.
pub fn load_bytes(path: &Path, bytes: Vec<u8>) -> Result<LoadedEpisodes, EpisodeFileError> {
    let text = decompress(path, bytes)?;
    if text.iter().all(u8::is_ascii_whitespace) {
        return Err(EpisodeFileError::EmptyFile { path: path.into() });
    }
    // The file is split into one raw slice per episode first, and each episode becomes a JSON tree only while it
    // is checked: a tree of a whole 100,000-episode file would take several times the text's memory.
    let Some((episodes, mut root)) = raw_episodes(&text) else {
        return Err(file_level_problem(path, &text));
    };
    if episodes.is_empty() {
        return Err(EpisodeFileError::NoEpisodes { path: path.into() });
    }
    let vocab = match root.remove("instruction_vocab") {
        None => None,
        Some(raw) if raw.get() == "null" => None,
        Some(raw) => {
            Some(
                serde_json::from_str(raw.get()).map_err(|e| EpisodeFileError::BadVocab {
                    path: path.into(),
                    message: e.to_string(),
                })?,
            )
        }
    };
    let mut loaded = LoadedEpisodes {
        path: path.into(),
        episodes: Vec::new(),
        rejected: Vec::new(),
        vocab,
    };
    for (index, raw) in episodes.iter().enumerate() {
        // Valid JSON: the root parse checked the whole text.
        let raw: Value = match json::parse(raw.get().as_bytes()) {
            Ok(value) => value,
            Err(e) => return Err(not_json(path, &text, e)),
        };
        let raw = &raw;
        match parse_episode(raw).and_then(Episode::from_record) {
            Ok(episode) => loaded.episodes.push(episode),
            Err(issues) => {
                let episode_id = episode_id_text(raw);
                loaded
                    .rejected
                    .extend(issues.into_iter().map(|issue| EpisodeIssue {
                        file: path.into(),
                        index,
                        episode_id: episode_id.clone(),
                        issue,
                    }));
            }
        }
    }
    Ok(loaded)
}

/// The top-level keys of a JSON object text and its `episodes` array, as raw slices of `text`; `None` if the text
/// is not such an object.
fn raw_episodes(text: &[u8]) -> Option<(Vec<&RawValue>, BTreeMap<String, &RawValue>)> {
    let text = std::str::from_utf8(text).ok()?;
    let mut root: BTreeMap<String, &RawValue> = serde_json::from_str(text).ok()?;
    let episodes = serde_json::from_str(root.remove("episodes")?.get()).ok()?;
    Some((episodes, root))
}

/// Why a text is not an object with an `episodes` array: read again as a whole JSON tree, which only a broken
/// file pays for.
fn file_level_problem(path: &Path, text: &[u8]) -> EpisodeFileError {
    let root = match parse_json(path, text) {
        Ok(root) => root,
        Err(e) => return e,
    };
    let what = match &root {
        Value::Object(root) => match root.get("episodes") {
            Some(Value::Array(_)) => "`episodes` could not be read as a list of episodes".into(),
            Some(other) => format!("`episodes` is {}, not an array", json_type(other)),
            None => "no `episodes` key".into(),
        },
        _ => format!("the top level is {}", json_type(&root)),
    };
    EpisodeFileError::NoEpisodesArray {
        path: path.into(),
        what,
    }
}

/// The episodes of `source` repeated under new ids `1..=count` (in file order, round robin) and written to `out`
/// (by its name, `.json` or `.json.gz`), with the ground truth beside `source`, if any, repeated beside `out`:
/// a large split for soak runs and memory limits, made from a small one.
pub fn save_repeated(
    source: &Path,
    count: usize,
    out: &Path,
) -> Result<(), super::GroundTruthError> {
    let loaded = load(source)?;
    let truth = super::load_beside(source)?;
    let mut repeated = Vec::with_capacity(count);
    let mut repeated_truth = Vec::new();
    for (i, original) in loaded.episodes.iter().cycle().take(count).enumerate() {
        repeated.push(original.clone().renumbered(i as u64 + 1));
        if let Some(path) = truth.as_ref().and_then(|t| t.get(original.id())) {
            repeated_truth.push(((i + 1).to_string(), path));
        }
    }
    save(out, &repeated, loaded.vocab.as_ref())?;
    if let (Some(_), Some(truth_path)) = (&truth, super::ground_truth_path(out)) {
        super::save_ground_truth(
            truth_path,
            repeated_truth.iter().map(|(id, path)| (id.as_str(), *path)),
        )?;
    }
    Ok(())
}

/// Write `episodes` (their on-disk records, y-up) and `vocab` to `path`, as `.json` or `.json.gz` by the name.
/// Deterministic: the same input gives the same bytes. Refuses an empty list and invalid records.
pub fn save(
    path: impl AsRef<Path>,
    episodes: &[Episode],
    vocab: Option<&InstructionVocab>,
) -> Result<(), EpisodeFileError> {
    let path = path.as_ref();
    let gzip = match path.file_name().and_then(|n| n.to_str()) {
        Some(name) if name.ends_with(".json.gz") => true,
        Some(name) if name.ends_with(".json") => false,
        _ => return Err(EpisodeFileError::UnknownExtension { path: path.into() }),
    };
    if episodes.is_empty() {
        return Err(EpisodeFileError::NoEpisodes { path: path.into() });
    }
    for (index, episode) in episodes.iter().enumerate() {
        if let Some(issue) = check_record(episode.record()).into_iter().next() {
            return Err(EpisodeFileError::InvalidEpisode(Box::new(EpisodeIssue {
                file: path.into(),
                index,
                episode_id: Some(episode.id().to_owned()),
                issue,
            })));
        }
    }

    #[derive(Serialize)]
    struct FileOut<'a> {
        episodes: Vec<&'a EpisodeRecord>,
        #[serde(skip_serializing_if = "Option::is_none")]
        instruction_vocab: Option<&'a InstructionVocab>,
    }
    let file = FileOut {
        episodes: episodes.iter().map(Episode::record).collect(),
        instruction_vocab: vocab,
    };
    write_json(path, &file, gzip)
}

/// `value` as compact JSON with one trailing newline, gzipped with a fixed header when `gzip`: the same value gives
/// the same bytes.
pub(super) fn write_json(
    path: &Path,
    value: &impl Serialize,
    gzip: bool,
) -> Result<(), EpisodeFileError> {
    let mut json = serde_json::to_vec(value).map_err(|source| EpisodeFileError::Encode {
        path: path.into(),
        source,
    })?;
    json.push(b'\n');

    let write_error = |source| EpisodeFileError::Io {
        path: path.into(),
        action: "write",
        source,
    };
    let bytes = if gzip {
        let mut encoder = GzBuilder::new()
            .mtime(0)
            .operating_system(255)
            .write(Vec::new(), Compression::default());
        encoder.write_all(&json).map_err(write_error)?;
        encoder.finish().map_err(write_error)?
    } else {
        json
    };
    fs::write(path, bytes).map_err(write_error)
}

/// The JSON text of a file, gunzipped if it starts with the gzip magic.
pub(super) fn read_text(path: &Path) -> Result<Vec<u8>, EpisodeFileError> {
    decompress(path, read_bytes(path)?)
}

fn read_bytes(path: &Path) -> Result<Vec<u8>, EpisodeFileError> {
    let io_error = |source| EpisodeFileError::Io {
        path: path.into(),
        action: "read",
        source,
    };
    // Refused before reading, so a huge file costs no memory.
    if fs::metadata(path).map_err(io_error)?.len() > MAX_EPISODE_TEXT_BYTES {
        return Err(EpisodeFileError::TooLarge {
            path: path.into(),
            what: "the file",
            limit_bytes: MAX_EPISODE_TEXT_BYTES,
        });
    }
    fs::read(path).map_err(io_error)
}

/// A buffered reader of the JSON text of `path` (gunzipped if it starts with the gzip magic, and cut after
/// [`MAX_EPISODE_TEXT_BYTES`]), for readers that parse as they decompress; `None` if the file cannot be opened.
pub(super) fn open_text(path: &Path) -> Option<Box<dyn std::io::BufRead>> {
    let mut file = std::io::BufReader::new(fs::File::open(path).ok()?);
    let gzip = std::io::BufRead::fill_buf(&mut file)
        .ok()?
        .starts_with(&GZIP_MAGIC);
    Some(if gzip {
        Box::new(std::io::BufReader::new(
            MultiGzDecoder::new(file).take(MAX_EPISODE_TEXT_BYTES),
        ))
    } else {
        Box::new(file.take(MAX_EPISODE_TEXT_BYTES))
    })
}

/// The JSON value of `text` read from `path` (floats correctly rounded); a syntax error names the line and column.
pub(super) fn parse_json(path: &Path, text: &[u8]) -> Result<Value, EpisodeFileError> {
    json::parse(text).map_err(|e| not_json(path, text, e))
}

/// The JSON text of a file: gunzipped if it starts with the gzip magic.
pub(super) fn decompress(path: &Path, bytes: Vec<u8>) -> Result<Vec<u8>, EpisodeFileError> {
    decompress_at_most(path, bytes, MAX_EPISODE_TEXT_BYTES)
}

fn decompress_at_most(
    path: &Path,
    bytes: Vec<u8>,
    limit_bytes: u64,
) -> Result<Vec<u8>, EpisodeFileError> {
    let too_large = |what| EpisodeFileError::TooLarge {
        path: path.into(),
        what,
        limit_bytes,
    };
    if bytes.len() as u64 > limit_bytes {
        return Err(too_large("the file"));
    }
    if bytes.starts_with(&GZIP_MAGIC) {
        let mut text = Vec::new();
        MultiGzDecoder::new(bytes.as_slice())
            .take(limit_bytes + 1)
            .read_to_end(&mut text)
            .map_err(|source| EpisodeFileError::Gzip {
                path: path.into(),
                source,
            })?;
        if text.len() as u64 > limit_bytes {
            return Err(too_large("the decompressed text"));
        }
        return Ok(text);
    }
    let named_gz = path
        .extension()
        .is_some_and(|ext| ext.eq_ignore_ascii_case("gz"));
    if named_gz {
        let first_bytes = if bytes.is_empty() {
            "none: the file is empty".to_owned()
        } else {
            bytes
                .iter()
                .take(4)
                .map(|b| format!("{b:02x}"))
                .collect::<Vec<_>>()
                .join(" ")
        };
        return Err(EpisodeFileError::NotGzip {
            path: path.into(),
            first_bytes,
        });
    }
    Ok(bytes)
}

fn not_json(path: &Path, text: &[u8], error: JsonSyntaxError) -> EpisodeFileError {
    // The bytes around the error position (the column is 1-based and points at the culprit).
    let near_error = text
        .split(|&b| b == b'\n')
        .nth(error.line.saturating_sub(1))
        .and_then(|line| line.get(error.column.saturating_sub(2)..))
        .map(|rest| &rest[..rest.len().min(12)])
        .unwrap_or_default();
    let python_literal = [&b"NaN"[..], b"Infinity"]
        .iter()
        .any(|literal| near_error.windows(literal.len()).any(|w| w == *literal));
    let hint = if python_literal {
        "; the file holds NaN or Infinity (Python's json writes them for non-finite floats, but they are not \
         JSON): fix the numbers where the file was made"
            .to_owned()
    } else {
        String::new()
    };
    EpisodeFileError::NotJson {
        path: path.into(),
        message: error.message,
        line: error.line,
        column: error.column,
        hint,
    }
}

#[cfg(test)]
mod tests {
    use std::io::Write as _;

    use proptest::prelude::*;

    use super::*;
    use crate::episodes::load_ground_truth_bytes;
    use crate::hostile_input::{
        apply_bytes, apply_values, byte_edits, cases, hostile_json, value_edits,
    };

    const NAME: &str = "hostile-episodes.json.gz";
    const SAMPLES: [&[u8]; 3] = [
        include_bytes!("../../tests/data/episodes/vlnce_sample.json"),
        include_bytes!("../../tests/data/episodes/rxrce_sample.json"),
        include_bytes!("../../tests/data/episodes/r2rce_published_layout.json"),
    ];

    fn gzip(bytes: &[u8]) -> Vec<u8> {
        gzip_at(bytes, Compression::fast())
    }

    fn gzip_at(bytes: &[u8], level: Compression) -> Vec<u8> {
        let mut encoder = flate2::write::GzEncoder::new(Vec::new(), level);
        encoder.write_all(bytes).expect("in memory");
        encoder.finish().expect("in memory")
    }

    /// The property of every episode-file input: episodes, rejected episodes or an error, each naming the file.
    fn loads_or_names_the_file(bytes: Vec<u8>) -> Result<(), TestCaseError> {
        let path = Path::new(NAME);
        match load_bytes(path, bytes.clone()) {
            Ok(loaded) => {
                for issue in &loaded.rejected {
                    prop_assert!(issue.to_string().contains(NAME), "{}", issue);
                }
                // What the campaign computes with must be finite in every episode that is accepted.
                for episode in &loaded.episodes {
                    let mut points = episode.reference_path().to_vec();
                    points.extend([episode.start_position(), episode.goal_position()]);
                    prop_assert!(
                        points.iter().all(|p| p.iter().all(|x| x.is_finite()))
                            && episode.start_yaw().is_finite()
                            && episode.goal_radius().is_finite(),
                        "episode {} was accepted with a non-finite number",
                        episode.id()
                    );
                }
            }
            Err(e) => prop_assert!(e.to_string().contains(NAME), "{}", e),
        }
        if let Err(e) = load_ground_truth_bytes(path, bytes) {
            prop_assert!(e.to_string().contains(NAME), "{}", e);
        }
        Ok(())
    }

    proptest! {
        #![proptest_config(cases())]

        #[test]
        fn edited_values_load_or_name_the_file(
            sample in 0..SAMPLES.len(),
            edits in value_edits(),
            compress in any::<bool>(),
        ) {
            let root: Value = serde_json::from_slice(SAMPLES[sample]).expect("the samples are JSON");
            let text = serde_json::to_vec(&apply_values(root, &edits)).expect("a JSON value serialises");
            loads_or_names_the_file(if compress { gzip(&text) } else { text })?;
        }

        #[test]
        fn edited_bytes_load_or_name_the_file(
            sample in 0..SAMPLES.len(),
            edits in byte_edits(),
            edit_the_gzip_stream in any::<bool>(),
        ) {
            let bytes = if edit_the_gzip_stream {
                apply_bytes(&gzip(SAMPLES[sample]), &edits)
            } else {
                apply_bytes(SAMPLES[sample], &edits)
            };
            loads_or_names_the_file(bytes)?;
        }

        #[test]
        fn any_json_value_loads_or_names_the_file(value in hostile_json()) {
            loads_or_names_the_file(serde_json::to_vec(&value).expect("a JSON value serialises"))?;
        }
    }

    #[test]
    fn a_gzip_bomb_is_refused_at_the_limit_naming_the_file() {
        // 1 MB of zeros compresses to about 1 kB: past a 64 kB limit the reader stops, without reading the rest.
        let bomb = gzip_at(&vec![b' '; 1 << 20], Compression::best());
        assert!(bomb.len() < 4096, "{}", bomb.len());
        let error = decompress_at_most(Path::new(NAME), bomb.clone(), 1 << 16).unwrap_err();
        assert!(
            matches!(
                error,
                EpisodeFileError::TooLarge {
                    what: "the decompressed text",
                    ..
                }
            ),
            "{error:?}"
        );
        let message = error.to_string();
        assert!(
            message.contains(NAME) && message.contains("65536 bytes") && message.contains("split"),
            "{message}"
        );
        // Under the limit the same stream reads whole.
        assert_eq!(
            decompress_at_most(Path::new(NAME), bomb, 1 << 21)
                .unwrap()
                .len(),
            1 << 20
        );
    }
}
