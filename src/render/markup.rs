//! Math-style label markup, a small subset of TeX: text between `$` signs is math, where
//! letters are italic, `_x` or `_{xy}` is a subscript and `^x` or `^{xy}` a superscript
//! (a script of one letter is italic, a longer one upright, as in "λ_max"); Greek letters
//! and symbols are written as Unicode. Outside `$...$` text is literal, and a `$` without
//! its partner is literal too, so plain labels never change.
//!
//! Examples: `"$k_p$ [A/m]"`, `"$Ω$ = $ω/ω_0$"`, `"$λ_{max}$ [1/s]"`, `"$z^2$"`.

/// Where a span sits relative to the baseline.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Script {
    /// On the baseline, full size.
    Base,
    /// Lowered and smaller.
    Sub,
    /// Raised and smaller.
    Super,
}

/// A run of text drawn in one face and position.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Span {
    /// The characters.
    pub text: String,
    /// Drawn in the italic face.
    pub italic: bool,
    /// Baseline position.
    pub script: Script,
}

/// The label with its markup removed, e.g. for file metadata: `"$k_p$ [A/m]"` -> `"k_p [A/m]"`.
pub fn plain(text: &str) -> String {
    spans(text)
        .iter()
        .map(|s| match s.script {
            Script::Base => s.text.clone(),
            Script::Sub => format!("_{}", s.text),
            Script::Super => format!("^{}", s.text),
        })
        .collect()
}

/// The spans of `text`, neighbours with the same face and position merged.
pub fn spans(text: &str) -> Vec<Span> {
    let mut out: Vec<Span> = Vec::new();
    let mut push = |text: &str, italic: bool, script: Script| {
        if text.is_empty() {
            return;
        }
        match out.last_mut() {
            Some(s) if s.italic == italic && s.script == script => s.text.push_str(text),
            _ => out.push(Span {
                text: text.to_string(),
                italic,
                script,
            }),
        }
    };
    let mut rest = text;
    while let Some(open) = rest.find('$') {
        let Some(len) = rest[open + 1..].find('$') else {
            break;
        };
        push(&rest[..open], false, Script::Base);
        math(&rest[open + 1..open + 1 + len], &mut push);
        rest = &rest[open + 2 + len..];
    }
    push(rest, false, Script::Base);
    out
}

/// Splits the math text `m` into pushed spans.
fn math(m: &str, push: &mut impl FnMut(&str, bool, Script)) {
    let chars: Vec<char> = m.chars().collect();
    let mut i = 0;
    while i < chars.len() {
        let c = chars[i];
        let script = match c {
            '_' => Some(Script::Sub),
            '^' => Some(Script::Super),
            _ => None,
        };
        match script {
            Some(script) if i + 1 < chars.len() => {
                let (body, next) = if chars[i + 1] == '{' {
                    match chars[i + 2..].iter().position(|&c| c == '}') {
                        Some(end) => (&chars[i + 2..i + 2 + end], i + 3 + end),
                        None => (&chars[i + 2..], chars.len()),
                    }
                } else {
                    (&chars[i + 1..i + 2], i + 2)
                };
                let body: String = body.iter().collect();
                let italic = body.chars().count() == 1 && body.chars().all(char::is_alphabetic);
                push(&body, italic, script);
                i = next;
            }
            _ => {
                push(&c.to_string(), c.is_alphabetic(), Script::Base);
                i += 1;
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn s(text: &str, italic: bool, script: Script) -> Span {
        Span {
            text: text.into(),
            italic,
            script,
        }
    }

    /// Oracle: the markup rules of the module comment, applied by hand.
    #[test]
    fn math_letters_are_italic_and_scripts_are_lowered_or_raised() {
        assert_eq!(
            spans("$k_p$ [A/m]"),
            vec![
                s("k", true, Script::Base),
                s("p", true, Script::Sub),
                s(" [A/m]", false, Script::Base)
            ]
        );
        assert_eq!(
            spans("$λ_{max}$ [1/s]"),
            vec![
                s("λ", true, Script::Base),
                s("max", false, Script::Sub),
                s(" [1/s]", false, Script::Base)
            ]
        );
        assert_eq!(
            spans("$z^2$"),
            vec![s("z", true, Script::Base), s("2", false, Script::Super)]
        );
        assert_eq!(
            spans("$Ω = ω/ω_0$"),
            vec![
                s("Ω", true, Script::Base),
                s(" = ", false, Script::Base),
                s("ω", true, Script::Base),
                s("/", false, Script::Base),
                s("ω", true, Script::Base),
                s("0", false, Script::Sub),
            ]
        );
    }

    /// Oracle: text without a pair of `$` is returned as one literal span.
    #[test]
    fn plain_text_is_untouched() {
        for t in ["kd_crit = 4.2", "cost $5", "x^2 [m]", ""] {
            let sp = spans(t);
            assert_eq!(plain(t), t);
            assert!(sp.len() <= 1 && sp.iter().all(|s| !s.italic && s.script == Script::Base));
        }
        assert_eq!(plain("$k_p$ [A/m]"), "k_p [A/m]");
    }
}
