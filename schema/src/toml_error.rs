//! The one way a TOML parse error is told: on one line. The `toml` crate's display quotes the
//! source over several lines (a snippet with a caret), which broke the one-line rule of every
//! `failed:` record and CLI error.

/// `e`, an error of parsing `text`, as "TOML parse error at line L, column C: MESSAGE" (lines
/// and columns from 1, columns in characters), or "TOML parse error: MESSAGE" when the error
/// has no position.
pub fn one_line(text: &str, e: &toml::de::Error) -> String {
    // A serde message may itself span lines (a custom `Deserialize`'s): fold them too.
    let message = e
        .message()
        .lines()
        .map(str::trim)
        .filter(|l| !l.is_empty())
        .collect::<Vec<_>>()
        .join("; ");
    match e.span() {
        Some(span) => {
            // `get`: a span off a char boundary must not panic; it then counts the whole text.
            let before = text.get(..span.start).unwrap_or(text);
            let line = before.matches('\n').count() + 1;
            let column = before.rsplit('\n').next().map_or(0, |l| l.chars().count()) + 1;
            format!("TOML parse error at line {line}, column {column}: {message}")
        }
        None => format!("TOML parse error: {message}"),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[derive(Debug, serde::Deserialize)]
    #[serde(deny_unknown_fields)]
    #[allow(dead_code)]
    struct T {
        a: u32,
    }

    fn err(text: &str) -> String {
        one_line(text, &toml::from_str::<T>(text).unwrap_err())
    }

    /// A syntax error, an unknown key and a line with a multi-byte character before the error:
    /// each is one line naming the line and the column, counted in characters.
    #[test]
    fn errors_are_one_line_naming_line_and_column() {
        for (text, at, says) in [
            ("a = 1\nb = \n", "line 2, column 5", ""),
            (
                "a = 1\n  zz = 2\n",
                "line 2, column 3",
                "unknown field `zz`",
            ),
            // `x` is the 9th character of its line but starts at byte 10.
            ("a = \"é\" x\n", "line 1, column 9", ""),
        ] {
            let s = err(text);
            let start = format!("TOML parse error at {at}: ");
            assert!(s.starts_with(&start), "{text:?}: {s}");
            assert!(s.contains(says), "{text:?}: {s}");
            assert!(!s.contains('\n'), "{text:?}: {s}");
        }
    }
}
