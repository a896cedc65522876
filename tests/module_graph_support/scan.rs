//! Rust source as far as the module graph needs it: tokens without comments and literals, and
//! from them one file's `mod` declarations, `use` trees and `crate::`/`super::` paths. Not a
//! parser of Rust: anything else in the file is skipped over.

/// An identifier, `::`, or one punctuation character; a literal is `"` and a number `0`, so
/// neither is ever taken for a path.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Token {
    pub text: String,
    pub line: u32,
}

/// Where a path starts.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Anchor {
    /// `crate::` (or `$crate::` in a macro).
    Crate,
    /// `super::`, this many times.
    Super(usize),
    /// `self::`.
    SelfModule,
    /// A bare first segment: a child module, a name imported into the scope, or another crate.
    Relative,
}

/// A path as written, with the module it was written in.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct RawPath {
    pub scope: Vec<String>,
    pub anchor: Anchor,
    pub segments: Vec<String>,
}

/// One leaf of a `use` tree.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Use {
    pub path: RawPath,
    /// The name it brings into scope (none for `*` and `as _`).
    pub name: Option<String>,
    /// At module level (not inside a function), so a child module can reach it as `super::name`.
    pub module_level: bool,
    pub line: u32,
}

/// What one file declares and refers to, test-only code left out.
#[derive(Debug, Default)]
pub struct FileItems {
    /// `mod x;`: the module path of each file module declared.
    pub file_modules: Vec<Vec<String>>,
    /// `mod x { ... }`: the module path of each inline module.
    pub inline_modules: Vec<Vec<String>>,
    pub uses: Vec<Use>,
    /// `crate::a::b` and `super::a` outside `use`, each with its line.
    pub paths: Vec<(RawPath, u32)>,
}

pub fn tokenize(src: &str) -> Vec<Token> {
    let chars: Vec<char> = src.chars().collect();
    let at = |i: usize| chars.get(i).copied().unwrap_or('\0');
    let mut tokens = Vec::new();
    let mut line = 1;
    let mut i = 0;
    let mut push = |text: &str, line: u32| {
        tokens.push(Token {
            text: text.to_owned(),
            line,
        })
    };
    while i < chars.len() {
        let c = chars[i];
        if c == '\n' {
            line += 1;
            i += 1;
        } else if c.is_whitespace() {
            i += 1;
        } else if c == '/' && at(i + 1) == '/' {
            while i < chars.len() && chars[i] != '\n' {
                i += 1;
            }
        } else if c == '/' && at(i + 1) == '*' {
            let mut depth = 0;
            loop {
                if i >= chars.len() {
                    break;
                } else if chars[i] == '/' && at(i + 1) == '*' {
                    depth += 1;
                    i += 2;
                } else if chars[i] == '*' && at(i + 1) == '/' {
                    depth -= 1;
                    i += 2;
                    if depth == 0 {
                        break;
                    }
                } else {
                    line += u32::from(chars[i] == '\n');
                    i += 1;
                }
            }
        } else if c == '"' {
            push("\"", line);
            i = skip_string(&chars, i + 1, &mut line);
        } else if c == '\'' {
            let (end, literal) = skip_char_or_lifetime(&chars, i);
            if literal {
                push("\"", line);
            }
            i = end;
        } else if c.is_alphabetic() || c == '_' {
            let start = i;
            while at(i).is_alphanumeric() || at(i) == '_' {
                i += 1;
            }
            let word: String = chars[start..i].iter().collect();
            let hashes = (i..).take_while(|&k| at(k) == '#').count();
            if matches!(word.as_str(), "r" | "br" | "cr") && at(i + hashes) == '"' {
                push("\"", line);
                i = skip_raw_string(&chars, i + hashes + 1, hashes, &mut line);
            } else if matches!(word.as_str(), "b" | "c") && at(i) == '"' {
                push("\"", line);
                i = skip_string(&chars, i + 1, &mut line);
            } else if word == "b" && at(i) == '\'' {
                push("\"", line);
                i = skip_char_or_lifetime(&chars, i).0;
            } else if word == "r" && hashes == 1 {
                // A raw identifier, r#name.
                let start = i + 1;
                i = start;
                while at(i).is_alphanumeric() || at(i) == '_' {
                    i += 1;
                }
                push(&chars[start..i].iter().collect::<String>(), line);
            } else {
                push(&word, line);
            }
        } else if c.is_ascii_digit() {
            while at(i).is_alphanumeric()
                || at(i) == '_'
                || (at(i) == '.' && at(i + 1).is_ascii_digit())
            {
                i += 1;
            }
            push("0", line);
        } else if c == ':' && at(i + 1) == ':' {
            push("::", line);
            i += 2;
        } else {
            push(&c.to_string(), line);
            i += 1;
        }
    }
    tokens
}

/// Past the char literal (`'x'`, `'\n'`, `'\u{..}'`) or lifetime (`'a`) whose quote is at `i`;
/// and whether it was a literal.
fn skip_char_or_lifetime(chars: &[char], i: usize) -> (usize, bool) {
    let at = |k: usize| chars.get(k).copied().unwrap_or('\0');
    if at(i + 1) == '\\' {
        let mut end = i + 3;
        while end < chars.len() && chars[end] != '\'' {
            end += 1;
        }
        (end + 1, true)
    } else if at(i + 2) == '\'' {
        (i + 3, true)
    } else {
        let mut end = i + 1;
        while at(end).is_alphanumeric() || at(end) == '_' {
            end += 1;
        }
        (end, false)
    }
}

/// Past the closing quote of a string whose opening quote is before `i`.
fn skip_string(chars: &[char], mut i: usize, line: &mut u32) -> usize {
    while i < chars.len() && chars[i] != '"' {
        if chars[i] == '\\' {
            i += 1; // the escaped character, a newline too (a line continuation)
        }
        *line += u32::from(chars.get(i) == Some(&'\n'));
        i += 1;
    }
    i + 1
}

/// Past the `"` + `hashes` `#` that end a raw string whose body starts at `i`.
fn skip_raw_string(chars: &[char], mut i: usize, hashes: usize, line: &mut u32) -> usize {
    while i < chars.len() {
        if chars[i] == '"' && (1..=hashes).all(|k| chars.get(i + k) == Some(&'#')) {
            return i + 1 + hashes;
        }
        *line += u32::from(chars[i] == '\n');
        i += 1;
    }
    i
}

fn is_identifier(text: &str) -> bool {
    text.starts_with(|c: char| c.is_alphabetic() || c == '_')
}

/// The declarations and references of a file whose module path is `base`. Items under a `cfg`
/// that is false in every non-test build (`#[cfg(test)]`) are skipped, and so is the whole
/// file under `#![cfg(test)]`.
pub fn scan(tokens: &[Token], base: &[String]) -> FileItems {
    let text = |i: usize| tokens.get(i).map_or("", |t| t.text.as_str());
    let mut items = FileItems::default();
    let mut scopes = vec![base.to_vec()];
    // One entry per open `{`: whether it opened an inline module.
    let mut braces: Vec<bool> = Vec::new();
    let mut i = 0;
    while i < tokens.len() {
        let scope = scopes.last().expect("the file's own scope").clone();
        match text(i) {
            "#" => {
                let (end, inner, compiled) = attribute(tokens, i);
                i = match (compiled, inner) {
                    (true, _) => end,
                    (false, true) if braces.is_empty() => return FileItems::default(),
                    (false, true) => end,
                    (false, false) => skip_item(tokens, end),
                };
                continue;
            }
            "mod" if is_identifier(text(i + 1)) => {
                let mut path = scope.clone();
                path.push(text(i + 1).to_owned());
                match text(i + 2) {
                    ";" => items.file_modules.push(path),
                    "{" => {
                        items.inline_modules.push(path.clone());
                        scopes.push(path);
                        braces.push(true);
                    }
                    _ => {}
                }
                i += 3;
                continue;
            }
            "use" => {
                let module_level = braces.last().is_none_or(|&module| module);
                let mut leaves = Vec::new();
                i = use_tree(tokens, i + 1, &mut Vec::new(), &mut leaves);
                for (segments, name, line) in leaves {
                    items.uses.push(Use {
                        path: raw_path(&scope, segments),
                        name,
                        module_level,
                        line,
                    });
                }
                continue;
            }
            "crate" | "super" if text(i + 1) == "::" => {
                let line = tokens[i].line;
                let mut segments = Vec::new();
                let mut j = i;
                while matches!(text(j), "crate" | "super") || is_identifier(text(j)) {
                    segments.push(text(j).to_owned());
                    if text(j + 1) != "::" || !is_identifier(text(j + 2)) {
                        break;
                    }
                    j += 2;
                }
                items.paths.push((raw_path(&scope, segments), line));
                i = j + 1;
                continue;
            }
            "{" => braces.push(false),
            // The guard pops every closing brace; one that closes an inline module ends its scope.
            "}" if braces.pop() == Some(true) => {
                scopes.pop();
            }
            _ => {}
        }
        i += 1;
    }
    items
}

/// The anchor of a path from its leading `crate`/`super`/`self` segments.
fn raw_path(scope: &[String], mut segments: Vec<String>) -> RawPath {
    let supers = segments.iter().take_while(|s| *s == "super").count();
    let (anchor, skip) = match segments.first().map(String::as_str) {
        Some("crate") => (Anchor::Crate, 1),
        Some("self") => (Anchor::SelfModule, 1),
        _ if supers > 0 => (Anchor::Super(supers), supers),
        _ => (Anchor::Relative, 0),
    };
    segments.drain(..skip);
    RawPath {
        scope: scope.to_vec(),
        anchor,
        segments,
    }
}

/// One `use` tree from `j` (after `use`, or inside braces); appends each leaf's full segments,
/// the name it binds and its line to `leaves`; returns the index after the tree (and after
/// the closing `;` at the top level).
fn use_tree(
    tokens: &[Token],
    mut j: usize,
    prefix: &mut Vec<String>,
    leaves: &mut Vec<(Vec<String>, Option<String>, u32)>,
) -> usize {
    let text = |i: usize| tokens.get(i).map_or("", |t| t.text.as_str());
    let outer = prefix.len();
    loop {
        match text(j) {
            "::" => j += 1,
            "{" => {
                j += 1;
                while j < tokens.len() && text(j) != "}" {
                    j = use_tree(tokens, j, prefix, leaves);
                    if text(j) == "," {
                        j += 1;
                    }
                }
                j += 1;
                break;
            }
            "*" => {
                let mut segments = prefix.clone();
                segments.push("*".to_owned());
                leaves.push((segments, None, tokens[j].line));
                j += 1;
                break;
            }
            word if is_identifier(word) => {
                let line = tokens[j].line;
                prefix.push(word.to_owned());
                j += 1;
                if text(j) == "::" {
                    continue;
                }
                let mut segments = prefix.clone();
                if word == "self" {
                    segments.pop();
                }
                let mut name = segments.last().cloned();
                if text(j) == "as" {
                    name = Some(text(j + 1).to_owned()).filter(|n| n != "_");
                    j += 2;
                }
                leaves.push((segments, name, line));
                break;
            }
            _ => break,
        }
    }
    prefix.truncate(outer);
    if outer == 0 && text(j) == ";" {
        j += 1;
    }
    j
}

/// The attribute at `i` (`#[..]` or `#![..]`): the index after it, whether it is an inner
/// attribute, and whether the code under it is compiled outside tests (only a `cfg` that is
/// false whatever the features and target says no).
fn attribute(tokens: &[Token], i: usize) -> (usize, bool, bool) {
    let text = |i: usize| tokens.get(i).map_or("", |t| t.text.as_str());
    let inner = text(i + 1) == "!";
    let open = i + 1 + usize::from(inner);
    let mut depth = 0;
    let mut end = open;
    while end < tokens.len() {
        match text(end) {
            "[" => depth += 1,
            "]" => {
                depth -= 1;
                if depth == 0 {
                    break;
                }
            }
            _ => {}
        }
        end += 1;
    }
    let compiled = if text(open + 1) == "cfg" && text(open + 2) == "(" {
        let mut j = open + 3;
        cfg_predicate(tokens, &mut j) != Some(false)
    } else {
        true
    };
    (end + 1, inner, compiled)
}

/// A `cfg` predicate outside tests: `Some(false)` for `test`, unknown (`None`) for features,
/// targets and the like, combined through `all`, `any` and `not`.
fn cfg_predicate(tokens: &[Token], j: &mut usize) -> Option<bool> {
    let text = |i: usize| tokens.get(i).map_or("", |t| t.text.as_str());
    let name = text(*j).to_owned();
    *j += 1;
    match text(*j) {
        "(" => {
            *j += 1;
            let mut values = Vec::new();
            while *j < tokens.len() && text(*j) != ")" {
                values.push(cfg_predicate(tokens, j));
                if text(*j) == "," {
                    *j += 1;
                }
            }
            *j += 1;
            match name.as_str() {
                "all" if values.contains(&Some(false)) => Some(false),
                "all" if values.iter().all(|v| *v == Some(true)) => Some(true),
                "any" if values.contains(&Some(true)) => Some(true),
                "any" if values.iter().all(|v| *v == Some(false)) => Some(false),
                "not" => values.first().copied().flatten().map(|v| !v),
                _ => None,
            }
        }
        "=" => {
            *j += 2;
            None
        }
        _ if name == "test" => Some(false),
        _ => None,
    }
}

/// Past the item starting at `i`: its closing `;` or the `}` of its body; stops before a `}`
/// that closes the enclosing block.
fn skip_item(tokens: &[Token], mut i: usize) -> usize {
    let mut depth = 0usize;
    while i < tokens.len() {
        match tokens[i].text.as_str() {
            "(" | "[" | "{" => depth += 1,
            ")" | "]" => depth = depth.saturating_sub(1),
            "}" if depth == 0 => return i,
            "}" => {
                depth -= 1;
                if depth == 0 {
                    return i + 1;
                }
            }
            ";" if depth == 0 => return i + 1,
            _ => {}
        }
        i += 1;
    }
    i
}
