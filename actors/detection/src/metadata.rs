//! What an ultralytics export says about itself in its ONNX metadata: `names`, a Python
//! dict literal (`{0: 'person', 1: 'bicycle'}`), and `imgsz`, a list (`[640, 640]`).

/// Why a metadata value cannot be read.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum MetadataError {
    /// `names` is not a dict of consecutive integers to strings.
    #[error("metadata `names` is not a {{index: 'name'}} dict: {0}")]
    Names(String),
    /// `imgsz` is not one or two positive integers.
    #[error("metadata `imgsz` is not [height, width] or a single size: {0}")]
    ImgSz(String),
}

/// Class names by index from a `names` value. Indices must be 0..n, each once.
pub fn parse_names(text: &str) -> Result<Vec<String>, MetadataError> {
    let err = |why: &str| MetadataError::Names(format!("{why} in {:?}", truncate(text)));
    let body = text.trim().strip_prefix('{').and_then(|t| t.strip_suffix('}')).ok_or_else(|| err("no braces"))?;
    let mut entries: Vec<(usize, String)> = Vec::new();
    let mut rest = body.trim_start();
    while !rest.is_empty() {
        let colon = rest.find(':').ok_or_else(|| err("an entry without `:`"))?;
        let index: usize = rest[..colon].trim().parse().map_err(|_| err("a key that is not an integer"))?;
        let (name, after) =
            python_string(rest[colon + 1..].trim_start()).ok_or_else(|| err("a value that is not a string"))?;
        entries.push((index, name));
        rest = after.trim_start();
        rest = match rest.strip_prefix(',') {
            Some(r) => r.trim_start(),
            None if rest.is_empty() => rest,
            None => return Err(err("entries not separated by `,`")),
        };
    }
    entries.sort_by_key(|e| e.0);
    if entries.is_empty() || entries.iter().enumerate().any(|(i, e)| e.0 != i) {
        return Err(err("indices that are not 0, 1, 2, … each once"));
    }
    Ok(entries.into_iter().map(|e| e.1).collect())
}

/// The input edge from an `imgsz` value: `[640, 640]`, `[640]` or `640`. Non-square sizes
/// are refused (the letterbox here is square).
pub fn parse_imgsz(text: &str) -> Result<u32, MetadataError> {
    let err = |why: &str| MetadataError::ImgSz(format!("{why} in {:?}", truncate(text)));
    let t = text.trim();
    let inner = t.strip_prefix('[').and_then(|t| t.strip_suffix(']')).unwrap_or(t);
    let sizes: Vec<u32> = inner
        .split(',')
        .map(|s| s.trim())
        .filter(|s| !s.is_empty())
        .map(|s| s.parse::<u32>().map_err(|_| err("a size that is not an integer")))
        .collect::<Result<_, _>>()?;
    match sizes[..] {
        [s] | [s, _] if s > 0 && sizes.iter().all(|&x| x == s) => Ok(s),
        [_, _] => Err(err("a non-square size")),
        _ => Err(err("not one or two positive sizes")),
    }
}

/// A Python string literal at the start of `s` ('…' or "…", with backslash escapes), and
/// what follows it.
fn python_string(s: &str) -> Option<(String, &str)> {
    let quote = s.chars().next().filter(|c| *c == '\'' || *c == '"')?;
    let mut out = String::new();
    let mut chars = s[1..].char_indices();
    while let Some((i, c)) = chars.next() {
        match c {
            '\\' => out.push(chars.next()?.1),
            c if c == quote => return Some((out, &s[1 + i + 1..])),
            c => out.push(c),
        }
    }
    None
}

fn truncate(text: &str) -> String {
    text.chars().take(80).collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ultralytics_names_parse() {
        let names = parse_names("{0: 'pedestrian', 1: 'people', 2: \"awning-tricycle\", 3: 'it\\'s'}").unwrap();
        assert_eq!(names, ["pedestrian", "people", "awning-tricycle", "it's"]);
        assert_eq!(parse_names("{1: 'b', 0: 'a',}").unwrap(), ["a", "b"]);
        for bad in ["", "{}", "[0, 1]", "{0: 'a', 2: 'c'}", "{0: a}", "{x: 'a'}", "{0: 'a' 1: 'b'}", "{0: 'a"] {
            assert!(parse_names(bad).is_err(), "{bad:?}");
        }
    }

    #[test]
    fn imgsz_parses() {
        assert_eq!(parse_imgsz("[640, 640]"), Ok(640));
        assert_eq!(parse_imgsz("[320]"), Ok(320));
        assert_eq!(parse_imgsz("320"), Ok(320));
        for bad in ["[640, 480]", "[]", "[0, 0]", "abc", "[640, 640, 3]"] {
            assert!(parse_imgsz(bad).is_err(), "{bad:?}");
        }
    }
}
