//! Reading a stored MPC problem (`corridor solve PROBLEM.json`) within limits: the file's
//! size, its JSON nesting (so an expression the API accepts is never refused by the JSON
//! reader, and a deeper one is refused with the limit's name) and the horizon.

use crate::CliError;
use corridor_api::MAX_EXPR_DEPTH;
use corridor_mpc::ProblemData;
use serde::Deserialize as _;
use std::path::Path;

/// The largest problem file read, bytes (64 MiB). A paper problem (N = 30) is a few hundred
/// kilobytes; [`MAX_HORIZON`] steps with every step's constraints at their own limits fit.
pub const MAX_PROBLEM_FILE_BYTES: u64 = 64 << 20;

/// The longest horizon `N` a problem file may ask for. The solve's time and memory grow with
/// `N` (N = 30,000 took minutes and 500 MB); the paper uses 30 and `corridor bench` 100 at
/// most, so 1000 leaves room for experiments while a solve still takes seconds.
pub const MAX_HORIZON: usize = 1000;

/// The deepest JSON nesting read: an expression nested [`MAX_EXPR_DEPTH`] deep (the API's
/// limit) takes two JSON levels per level (`{"Unary": ["Neg", …]}`), plus the levels of the
/// problem around it (steps, constraints, …). serde_json's own limit (128) stopped at about
/// 61 expression levels.
pub const MAX_JSON_DEPTH: usize = 2 * MAX_EXPR_DEPTH + 16;

/// Reads and checks the problem in `path`.
///
/// # Errors
/// [`CliError::Input`] naming the file and, for a limit, the limit and the value.
pub(crate) fn read(path: &Path) -> Result<ProblemData, CliError> {
    let name = path.display();
    let size = std::fs::metadata(path)
        .map_err(|e| CliError::Input(format!("cannot read {name}: {e}")))?
        .len();
    if size > MAX_PROBLEM_FILE_BYTES {
        return Err(CliError::Input(format!(
            "{name} is {size} bytes, over the limit of {MAX_PROBLEM_FILE_BYTES} \
             (MAX_PROBLEM_FILE_BYTES)"
        )));
    }
    let text = std::fs::read_to_string(path)
        .map_err(|e| CliError::Input(format!("cannot read {name}: {e}")))?;
    let depth = json_depth(&text);
    if depth > MAX_JSON_DEPTH {
        return Err(CliError::Input(format!(
            "{name} nests {depth} levels deep, over the limit of {MAX_JSON_DEPTH} (MAX_JSON_DEPTH: \
             expressions may nest MAX_EXPR_DEPTH = {MAX_EXPR_DEPTH} deep)"
        )));
    }
    let mut de = serde_json::Deserializer::from_str(&text);
    // The depth was bounded above; serde_json's own, lower limit would refuse expressions
    // the API accepts.
    de.disable_recursion_limit();
    let data = ProblemData::deserialize(&mut de)
        .and_then(|d| de.end().map(|()| d))
        .map_err(|e| {
            CliError::Input(format!(
                "{name} is not a valid problem (corridor_mpc::ProblemData JSON): {e}"
            ))
        })?;
    if data.horizon() > MAX_HORIZON {
        return Err(CliError::Input(format!(
            "{name}: the horizon N is {}, over the limit of {MAX_HORIZON} (MAX_HORIZON)",
            data.horizon()
        )));
    }
    Ok(data)
}

/// The deepest nesting of `[` and `{` in JSON `text` (outside strings).
fn json_depth(text: &str) -> usize {
    let (mut depth, mut max) = (0usize, 0usize);
    let (mut in_string, mut escaped) = (false, false);
    for b in text.bytes() {
        if in_string {
            match b {
                _ if escaped => escaped = false,
                b'\\' => escaped = true,
                b'"' => in_string = false,
                _ => {}
            }
            continue;
        }
        match b {
            b'"' => in_string = true,
            b'[' | b'{' => {
                depth += 1;
                max = max.max(depth);
            }
            b']' | b'}' => depth = depth.saturating_sub(1),
            _ => {}
        }
    }
    max
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn depth_ignores_brackets_in_strings() {
        assert_eq!(json_depth(r#"{"a": [1, {"b": "[[[{"}]}"#), 3);
        assert_eq!(json_depth(r#""\"[""#), 0);
        assert_eq!(json_depth("[[[]]]"), 3);
    }
}
