//! Instruction text → the model's token ids: the episode files' tokenisation (`episodes::tokenize`), each word's
//! index in the model's vocabulary (`<unk>` if absent), cut or padded with `<pad>` to the model's length.

use std::collections::{BTreeSet, HashMap};

use crate::episodes::tokenize;

/// Index of `<pad>`.
pub const PAD: u32 = 0;
/// Index of `<unk>`.
pub const UNK: u32 = 1;

/// The vocabulary of `texts`: `<pad>`, `<unk>`, then their words sorted.
pub fn vocabulary<S: AsRef<str>>(texts: &[S]) -> Vec<String> {
    let words: BTreeSet<String> = texts.iter().flat_map(|t| tokenize(t.as_ref())).collect();
    ["<pad>", "<unk>"]
        .into_iter()
        .map(str::to_string)
        .chain(words)
        .collect()
}

/// Maps words to ids for one vocabulary.
#[derive(Clone, Debug)]
pub struct Tokenizer {
    ids: HashMap<String, u32>,
    len: usize,
}

impl Tokenizer {
    /// A tokenizer for `vocab`, giving `len` ids per text.
    pub fn new(vocab: &[String], len: usize) -> Tokenizer {
        let ids = vocab
            .iter()
            .enumerate()
            .map(|(i, w)| (w.clone(), i as u32))
            .collect();
        Tokenizer { ids, len }
    }

    /// The id of `word` (lower case), if the vocabulary has it.
    pub fn id(&self, word: &str) -> Option<u32> {
        self.ids.get(word).copied()
    }

    /// The ids of `text`, exactly `len` of them.
    pub fn encode(&self, text: &str) -> Vec<u32> {
        let mut ids: Vec<u32> = tokenize(text)
            .iter()
            .map(|w| self.ids.get(w).copied().unwrap_or(UNK))
            .take(self.len)
            .collect();
        ids.resize(self.len, PAD);
        ids
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn words_map_to_sorted_indices_unknown_to_unk_and_pads_fill() {
        let vocab = vocabulary(&["Walk past the sofa.", "Stop by the sofa"]);
        assert_eq!(
            vocab,
            ["<pad>", "<unk>", "by", "past", "sofa", "stop", "the", "walk"]
        );
        let tokenizer = Tokenizer::new(&vocab, 5);
        assert_eq!(
            tokenizer.encode("walk past the fridge"),
            [7, 3, 6, UNK, PAD]
        );
        assert_eq!(tokenizer.encode("the the the the the the the").len(), 5);
    }
}
