//! Reading JSON from clients and files: `from_json` names the path of the field at fault and
//! tells syntax from data errors; [`body::JsonBody`] does the same for HTTP request bodies with
//! a size limit. Used by the API, the WebSocket, recordings and the tracker's calibration. Must
//! not know what the values mean (checking them is their module's job), and this file knows no
//! HTTP, so that recordings and the calibration file read JSON without the HTTP layer.

pub mod body;

pub use body::{BODY_LIMIT, BodyTimeout, JsonBody};

use serde::de::DeserializeOwned;

/// Why bytes could not be read as a value.
#[derive(Debug, PartialEq)]
pub enum ParseError {
    /// Not JSON at all.
    Syntax(String),
    /// JSON, but a field is of the wrong type, missing, unknown or out of range.
    Invalid(String),
}

impl std::fmt::Display for ParseError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            ParseError::Syntax(m) | ParseError::Invalid(m) => f.write_str(m),
        }
    }
}

impl std::error::Error for ParseError {}

/// Reads exactly one JSON value into `T`, naming the path of the field at fault
/// (`containers[1].shape...`). Anything but whitespace after the value is a syntax error: a
/// body or file with two values, or one cut and pasted twice, is not half accepted.
pub fn from_json<T: DeserializeOwned>(bytes: &[u8]) -> Result<T, ParseError> {
    let de = &mut serde_json::Deserializer::from_slice(bytes);
    match serde_path_to_error::deserialize::<_, T>(&mut *de) {
        Ok(v) => de
            .end()
            .map(|()| v)
            .map_err(|e| ParseError::Syntax(format!("after the JSON value: {e}"))),
        Err(e) => {
            let path = e.path().to_string();
            let inner = e.into_inner();
            let at = if path == "." {
                String::new()
            } else {
                format!("{path}: ")
            };
            match inner.classify() {
                serde_json::error::Category::Data => {
                    Err(ParseError::Invalid(format!("{at}{inner}")))
                }
                _ => Err(ParseError::Syntax(format!("{at}{inner}"))),
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn text_after_the_value_is_a_syntax_error() {
        let e = from_json::<serde_json::Value>(br#"{"position":[0,0,0]} trailing"#).unwrap_err();
        assert!(
            matches!(&e, ParseError::Syntax(m) if m.contains("trailing characters")),
            "{e}"
        );
        assert!(from_json::<serde_json::Value>(b"{} {}").is_err());
        assert_eq!(
            from_json::<serde_json::Value>(b" {\"a\": 1}\n\t ").unwrap(),
            serde_json::json!({"a": 1})
        );
    }
}
