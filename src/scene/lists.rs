//! The length of a scene's lists, counted on the text before any parsing: a 1 MiB scene of
//! one long list (half a million numbers) would otherwise become hundreds of MB of parsed
//! values before a field's own limit could refuse it.

/// The most fields, table headers and list or inline-table elements a scene may hold in all;
/// real scenes hold a few dozen fields and lists of up to 64 initial states of 4 numbers.
pub const MAX_ENTRIES: usize = 4096;

/// The deepest nesting of lists and inline tables a scene may use (real scenes nest 2 deep).
pub const MAX_NESTING: usize = 8;

/// Where `text` passes [`MAX_ENTRIES`] entries in all (list elements counted by their
/// separating commas, fields by their `=`) or nests deeper than [`MAX_NESTING`], with the
/// reason: the byte offset of the value (or the outermost `[` or `{` of the list) that does,
/// so that the caller can name its field; `None` when neither happens. Strings and comments
/// are skipped.
pub fn too_big(text: &str) -> Option<(usize, String)> {
    let bytes = text.as_bytes();
    let (mut depth, mut outer, mut entries) = (0usize, 0usize, 0usize);
    // After `=` on a line at depth 0: a `[` opens an array, not a table header.
    let mut in_value = false;
    let mut i = 0;
    while i < bytes.len() {
        match bytes[i] {
            b'"' | b'\'' => {
                i = string_end(bytes, i);
                continue;
            }
            b'#' => {
                while i < bytes.len() && bytes[i] != b'\n' {
                    i += 1;
                }
                continue;
            }
            b'\n' if depth == 0 => in_value = false,
            b'=' if depth == 0 => {
                in_value = true;
                outer = i + 1;
                entries += 1;
            }
            b'[' if depth == 0 && !in_value => {
                // A `[table]` or `[[array of tables]]` header.
                entries += 1;
                while i < bytes.len() && bytes[i] != b'\n' {
                    i += 1;
                }
                continue;
            }
            b'[' | b'{' => {
                if depth == 0 {
                    outer = i;
                }
                depth += 1;
                if depth > MAX_NESTING {
                    return Some((outer, format!("lists nested more than {MAX_NESTING} deep")));
                }
            }
            b']' | b'}' => depth = depth.saturating_sub(1),
            b',' if depth > 0 => entries += 1,
            _ => {}
        }
        if entries > MAX_ENTRIES {
            let why = format!(
                "more than {MAX_ENTRIES} fields and list elements; scenes are short (each \
                 list's limit: `maglev-bif schema`)"
            );
            return Some((outer, why));
        }
        i += 1;
    }
    None
}

/// The index just past the string that starts at `start` (basic or literal, single- or
/// multi-line), or the end of the text for an unterminated one.
fn string_end(bytes: &[u8], start: usize) -> usize {
    let q = bytes[start];
    let triple = bytes[start..].starts_with(&[q, q, q]);
    let mut i = start + if triple { 3 } else { 1 };
    while i < bytes.len() {
        if q == b'"' && bytes[i] == b'\\' {
            i += 2;
            continue;
        }
        if bytes[i] == q && (!triple || bytes[i..].starts_with(&[q, q, q])) {
            return i + if triple { 3 } else { 1 };
        }
        if !triple && bytes[i] == b'\n' {
            return i;
        }
        i += 1;
    }
    bytes.len()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn list(n: usize) -> String {
        format!("[{}]", vec!["0"; n].join(", "))
    }

    /// Oracle: hand-written TOML texts whose entry counts are known.
    #[test]
    fn counts_entries_outside_strings_and_comments() {
        // 4 fields and headers, and a list of MAX_ENTRIES - 3 elements (MAX_ENTRIES - 4 commas).
        let ok = format!(
            "title = \"a, b, [c], {{d}}\"\n# , , , [\n[plot]\n[[x.y]]\nx0 = {}\n",
            list(MAX_ENTRIES - 3)
        );
        assert_eq!(too_big(&ok), None);
        let text = format!("title = 't'\n[plot]\nx0 = {}\n", list(MAX_ENTRIES));
        let at = too_big(&text).map(|(at, _)| at);
        assert_eq!(at, text.find("x0 = ").map(|i| i + 5));
        // Many short lists count together; so do inline tables and plain fields.
        let many = format!("a = [{}]\n", vec!["[0, 0, 0, 0, 0]"; 1000].join(", "));
        assert!(too_big(&many).is_some());
        let keys = |k: usize| format!("k{k} = 1");
        let table = format!(
            "a = {{ {} }}\n",
            (0..5000).map(keys).collect::<Vec<_>>().join(", ")
        );
        assert_eq!(too_big(&table).map(|(at, _)| at), Some(4));
        let fields: String = (0..5000).map(|k| keys(k) + "\n").collect();
        let at = too_big(&fields).map(|(at, _)| at);
        assert_eq!(at, fields.find("k4096 =").map(|i| i + 7));
        // Strings are elements like numbers; commas inside strings of every kind are not.
        let words = format!("f = [{}]\n", vec!["\"png\""; MAX_ENTRIES + 1].join(","));
        assert_eq!(too_big(&words).map(|(at, _)| at), Some(4));
        let s = format!(
            "a = [\"{0}\", '{0}', \"\"\"{0}\n\"\"\", '''{0}''']\n",
            ",".repeat(5000)
        );
        assert_eq!(too_big(&s), None);
    }

    /// Oracle: nesting depths written by hand.
    #[test]
    fn refuses_lists_nested_deeper_than_the_limit() {
        let nest = |d: usize| format!("a = {}{}\n", "[".repeat(d), "]".repeat(d));
        assert!(too_big(&nest(MAX_NESTING + 1)).is_some_and(|(_, why)| why.contains("nested")));
        assert_eq!(too_big(&nest(MAX_NESTING)), None);
    }
}
