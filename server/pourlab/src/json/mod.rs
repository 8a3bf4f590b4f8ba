//! Reading JSON from clients and files: `from_json` names the path of the field at fault and
//! tells syntax from data errors; [`body::JsonBody`] does the same for HTTP request bodies with
//! a size limit. Used by the API, the WebSocket, recordings and the tracker's calibration. Must
//! not know what the values mean (checking them is their module's job), and this file knows no
//! HTTP, so that recordings and the calibration file read JSON without the HTTP layer.

pub mod body;

pub use body::{BODY_LIMIT, BodyTimeout, JsonBody};

use serde::Deserialize;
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

/// Reads exactly one JSON object into `T`, naming the path of the field at fault
/// (`containers[1].shape...`). Anything but whitespace after the value is a syntax error: a
/// body or file with two values, or one cut and pasted twice, is not half accepted. Every
/// message, body and file this server reads is an object, and serde would read an array as a
/// struct's fields in order, so any other value is refused as invalid. The text is read as JSON
/// first and then as `T`, so that what is JSON but not a `T` (a position of four numbers) is
/// invalid data, never a syntax error.
pub fn from_json<T: DeserializeOwned>(bytes: &[u8]) -> Result<T, ParseError> {
    let de = &mut serde_json::Deserializer::from_slice(bytes);
    let value =
        serde_json::Value::deserialize(&mut *de).map_err(|e| ParseError::Syntax(e.to_string()))?;
    de.end()
        .map_err(|e| ParseError::Syntax(format!("after the JSON value: {e}")))?;
    if !value.is_object() {
        return Err(ParseError::Invalid(format!(
            "expected a JSON object, got {}",
            kind_of(&value)
        )));
    }
    serde_path_to_error::deserialize::<_, T>(value).map_err(|e| {
        let path = e.path().to_string();
        let at = if path == "." {
            String::new()
        } else {
            format!("{path}: ")
        };
        ParseError::Invalid(format!("{at}{}", e.into_inner()))
    })
}

fn kind_of(value: &serde_json::Value) -> &'static str {
    match value {
        serde_json::Value::Null => "null",
        serde_json::Value::Bool(_) => "a boolean",
        serde_json::Value::Number(_) => "a number",
        serde_json::Value::String(_) => "a string",
        serde_json::Value::Array(_) => "an array",
        serde_json::Value::Object(_) => "an object",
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

    #[derive(Debug, serde::Deserialize)]
    #[serde(deny_unknown_fields)]
    struct Pose {
        position: [f64; 3],
    }

    #[test]
    fn anything_but_an_object_is_invalid() {
        for text in ["[[0, 0, 0]]", "[null, null]", "3", "\"cup\"", "null"] {
            let e = from_json::<Pose>(text.as_bytes()).unwrap_err();
            assert!(
                matches!(&e, ParseError::Invalid(m) if m.starts_with("expected a JSON object")),
                "{text}: {e:?}"
            );
        }
    }

    #[test]
    fn json_that_is_not_the_type_is_invalid_and_names_the_field() {
        let ok = from_json::<Pose>(br#"{"position": [0, 0.1, 0]}"#).unwrap();
        assert_eq!(ok.position, [0.0, 0.1, 0.0]);
        let e = from_json::<Pose>(br#"{"position": [0, 0.1, 0, 0]}"#).unwrap_err();
        assert!(
            matches!(&e, ParseError::Invalid(m) if m.starts_with("position: ") && m.contains("length")),
            "{e:?}"
        );
        let e = from_json::<Pose>(br#"{"position": [0, 0.1, 0], "x": 1}"#).unwrap_err();
        assert!(
            matches!(&e, ParseError::Invalid(m) if m.contains("x")),
            "{e:?}"
        );
        assert!(matches!(
            from_json::<Pose>(br#"{"position": [0, 0.1"#),
            Err(ParseError::Syntax(_))
        ));
    }
}
