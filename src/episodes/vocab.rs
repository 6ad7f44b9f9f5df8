//! Building an `instruction_vocab` and instruction tokens from instruction texts.
//!
//! Tokenisation: the text is lower-cased and split on every character that is not alphanumeric
//! (`char::is_alphanumeric`, so Unicode letters and digits stay), empty pieces are dropped: `"Turn left, then
//! STOP."` → `["turn", "left", "then", "stop"]`. The vocabulary is the sorted set of all words of all texts
//! (byte order of the UTF-8 strings); a token is the word's index in `word_list`. Unlike R2R-CE's own vocabulary
//! there is no `<PAD>`/`<UNK>` entry and tokens are not padded: every word of the given texts is in the list.

use std::collections::BTreeSet;

use serde_json::Map;

use super::format::InstructionVocab;

/// The words of `text`: lower-case, split on non-alphanumeric characters, empty pieces dropped.
pub fn tokenize(text: &str) -> Vec<String> {
    text.split(|c: char| !c.is_alphanumeric())
        .filter(|w| !w.is_empty())
        .map(str::to_lowercase)
        .collect()
}

/// The sorted vocabulary of `texts` and, for each text in order, its tokens (indices into `word_list`).
pub fn build_instruction_vocab<S: AsRef<str>>(texts: &[S]) -> (InstructionVocab, Vec<Vec<u64>>) {
    let words: Vec<Vec<String>> = texts.iter().map(|t| tokenize(t.as_ref())).collect();
    let word_list: Vec<String> = words
        .iter()
        .flatten()
        .cloned()
        .collect::<BTreeSet<_>>()
        .into_iter()
        .collect();
    let tokens = words
        .iter()
        .map(|text| {
            text.iter()
                .filter_map(|w| word_list.binary_search(w).ok())
                .map(|i| i as u64)
                .collect()
        })
        .collect();
    (
        InstructionVocab {
            word_list,
            extra: Map::new(),
        },
        tokens,
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn splits_on_punctuation_and_lowercases() {
        assert_eq!(
            tokenize("Turn left, then STOP.  Wait-here"),
            ["turn", "left", "then", "stop", "wait", "here"]
        );
    }

    #[test]
    fn vocab_is_sorted_and_tokens_index_it() {
        let (vocab, tokens) = build_instruction_vocab(&["Go to the door.", "the Door, then stop"]);
        assert_eq!(vocab.word_list, ["door", "go", "stop", "the", "then", "to"]);
        assert_eq!(tokens, [vec![1, 5, 3, 0], vec![3, 0, 4, 2]]);
    }
}
