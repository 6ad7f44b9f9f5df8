//! Parsing episode files with `serde_json` (built with `float_roundtrip`, so every float written by gaitgap reads
//! back bit-exactly), keeping the position of a syntax error for the message.

use serde_json::Value;

/// A JSON syntax error and where it is.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct JsonSyntaxError {
    /// What is wrong, in serde_json's words.
    pub message: String,
    /// 1-based line.
    pub line: usize,
    /// 1-based column (in bytes).
    pub column: usize,
}

/// Parses a whole JSON text.
pub fn parse(bytes: &[u8]) -> Result<Value, JsonSyntaxError> {
    serde_json::from_slice(bytes).map_err(|e| {
        // serde_json's text ends in " at line L column C"; the position is kept as numbers instead.
        let text = e.to_string();
        let message = text
            .rsplit_once(" at line ")
            .map_or(text.as_str(), |(m, _)| m)
            .to_string();
        JsonSyntaxError {
            message,
            line: e.line(),
            column: e.column(),
        }
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn floats_round_trip_bit_exactly() {
        for x in [
            13.901798301695521_f64,
            0.1 + 0.2,
            1e-300,
            -7.123456789012345e12,
        ] {
            let text = serde_json::to_string(&x).expect("finite");
            assert_eq!(
                parse(text.as_bytes()).expect("valid").as_f64(),
                Some(x),
                "{text}"
            );
        }
    }

    #[test]
    fn syntax_errors_carry_their_position() {
        let error = parse(b"{\n  \"a\": [1, 2,,]\n}").unwrap_err();
        assert_eq!(error.line, 2);
        assert!(error.column > 10, "{error:?}");
    }
}
