//! Hostile inputs for the property tests of every parser (episode files, sweep and robot TOML, MCAP recovery):
//! a valid file, mutated. The fuzz targets under `fuzz/` search the same entry points for hours; these run a few
//! thousand cases in seconds in the ordinary suite.
//!
//! Two mutators, because random bytes alone almost never get past a parser's syntax check: byte edits (flips,
//! cuts, inserts) test the syntax layer, and value replacements in a JSON tree (extreme numbers, wrong types,
//! deep nesting, huge strings) test the validation behind it.

use proptest::prelude::*;
use proptest::sample::Index;
use serde_json::Value;

/// One edit of a byte string.
#[derive(Clone, Debug)]
pub enum ByteEdit {
    /// Set the byte at the index.
    Set(Index, u8),
    /// Remove up to `len` bytes from the index.
    Cut(Index, usize),
    /// Insert the bytes at the index.
    Insert(Index, Vec<u8>),
    /// Keep only a prefix (a killed writer).
    Truncate(Index),
}

/// A few byte edits.
pub fn byte_edits() -> impl Strategy<Value = Vec<ByteEdit>> {
    let edit = prop_oneof![
        (any::<Index>(), any::<u8>()).prop_map(|(i, b)| ByteEdit::Set(i, b)),
        (any::<Index>(), 1usize..64).prop_map(|(i, n)| ByteEdit::Cut(i, n)),
        (any::<Index>(), prop::collection::vec(any::<u8>(), 1..16))
            .prop_map(|(i, b)| ByteEdit::Insert(i, b)),
        any::<Index>().prop_map(ByteEdit::Truncate),
    ];
    prop::collection::vec(edit, 1..6)
}

/// `bytes` with `edits` applied in order.
pub fn apply_bytes(bytes: &[u8], edits: &[ByteEdit]) -> Vec<u8> {
    let mut out = bytes.to_vec();
    for edit in edits {
        if out.is_empty() {
            break;
        }
        match edit {
            ByteEdit::Set(at, byte) => {
                let i = at.index(out.len());
                out[i] = *byte;
            }
            ByteEdit::Cut(at, len) => {
                let i = at.index(out.len());
                let end = (i + len).min(out.len());
                out.drain(i..end);
            }
            ByteEdit::Insert(at, inserted) => {
                let i = at.index(out.len() + 1);
                out.splice(i..i, inserted.iter().copied());
            }
            ByteEdit::Truncate(at) => out.truncate(at.index(out.len())),
        }
    }
    out
}

/// A JSON value a hostile file might hold where a valid one holds something else.
pub fn hostile_json() -> impl Strategy<Value = Value> {
    let leaf = prop_oneof![
        Just(Value::Null),
        any::<bool>().prop_map(Value::Bool),
        prop_oneof![
            Just(0.0),
            Just(-1.0),
            Just(1e300),
            Just(-1e300),
            Just(f64::MIN_POSITIVE),
            Just(1e-300),
            any::<f64>().prop_filter("JSON has no NaN or infinity", |x| x.is_finite()),
        ]
        .prop_map(|x| serde_json::json!(x)),
        any::<i64>().prop_map(|x| serde_json::json!(x)),
        any::<u64>().prop_map(|x| serde_json::json!(x)),
        ".{0,12}".prop_map(Value::String),
        (1usize..4096).prop_map(|n| Value::String("x".repeat(n))),
    ];
    leaf.prop_recursive(4, 32, 6, |inner| {
        prop_oneof![
            prop::collection::vec(inner.clone(), 0..6).prop_map(Value::Array),
            prop::collection::btree_map("[a-z_]{1,12}", inner, 0..4)
                .prop_map(|m| Value::Object(m.into_iter().collect())),
        ]
    })
}

/// A replacement of one node of a JSON tree, picked by walking from the root.
#[derive(Clone, Debug)]
pub struct ValueEdit {
    /// Child choices from the root; the walk stops early where a node has no children.
    pub path: Vec<Index>,
    /// Stop the walk after this many steps (0: replace the root).
    pub depth: usize,
    /// The new value.
    pub value: Value,
    /// Remove the node instead (objects and arrays only).
    pub remove: bool,
}

/// A few node replacements.
pub fn value_edits() -> impl Strategy<Value = Vec<ValueEdit>> {
    let edit = (
        prop::collection::vec(any::<Index>(), 8),
        1usize..8,
        hostile_json(),
        prop::bool::weighted(0.2),
    )
        .prop_map(|(path, depth, value, remove)| ValueEdit {
            path,
            depth,
            value,
            remove,
        });
    prop::collection::vec(edit, 1..4)
}

/// `root` with `edits` applied.
pub fn apply_values(mut root: Value, edits: &[ValueEdit]) -> Value {
    for edit in edits {
        edit_node(&mut root, &edit.path, edit.depth, edit);
    }
    root
}

fn edit_node(node: &mut Value, path: &[Index], depth: usize, edit: &ValueEdit) {
    let children = match node {
        Value::Array(items) => items.len(),
        Value::Object(map) => map.len(),
        _ => 0,
    };
    let Some((choice, rest)) = path.split_first() else {
        *node = edit.value.clone();
        return;
    };
    if depth == 0 || children == 0 {
        *node = edit.value.clone();
        return;
    }
    let i = choice.index(children);
    // The last step may remove the child instead of descending into it.
    if edit.remove && depth == 1 {
        match node {
            Value::Array(items) => {
                items.remove(i);
            }
            Value::Object(map) => {
                if let Some(key) = map.keys().nth(i).cloned() {
                    map.remove(&key);
                }
            }
            _ => {}
        }
        return;
    }
    let child = match node {
        Value::Array(items) => items.get_mut(i),
        Value::Object(map) => map.values_mut().nth(i),
        _ => None,
    };
    if let Some(child) = child {
        edit_node(child, rest, depth - 1, edit);
    }
}

/// The number of cases each property runs: a few thousand in the release suite, where each takes microseconds.
pub fn cases() -> ProptestConfig {
    ProptestConfig {
        cases: 2000,
        // Failures are reported with their minimal input; no files are written into the source tree.
        failure_persistence: None,
        ..ProptestConfig::default()
    }
}
