//! The SpaceEx analysis configuration (`.cfg`): lines `key = value`, a
//! value either to the end of its line or in double quotes (which may span
//! lines), comments from `#` or `//` to the end of a line.
//!
//! Read: `system`, `initially`, `forbidden`, `time-horizon`,
//! `sampling-time`, `iter-max` and `output-variables`. Every other option
//! (`scenario`, `directions`, `rel-err`, `zono.nTaylor`, the keys of a
//! `[nonlinear]` section, …) belongs to SpaceEx's own algorithms; it is
//! accepted, may be given more than once, and is listed once in
//! [`SxConfig::ignored`]. An empty `initially` or `forbidden` (`""`) is
//! as if it were not given: no constraint, no forbidden set.

use super::error::{SxError, SxErrorKind};
use super::read::is_sx_name;
use super::source::{Source, SxText};
use std::sync::Arc;

/// A `.cfg` file, read.
#[derive(Debug, Clone)]
pub struct SxConfig {
    /// `system`: the component to analyse.
    pub system: Option<String>,
    /// `initially`: the initial states, as text (parsed against the
    /// flattened system's variables and locations).
    pub initially: Option<SxText>,
    /// `forbidden`: the unsafe states, as text.
    pub forbidden: Option<SxText>,
    /// `time-horizon`: how far in time to analyse or simulate.
    pub time_horizon: Option<f64>,
    /// `sampling-time`: SpaceEx's time step; simulation records a sample at
    /// least this often.
    pub sampling_time: Option<f64>,
    /// `iter-max`: at most this many jumps (SpaceEx's `-1`, unlimited, is
    /// `None`, as is an absent option).
    pub iter_max: Option<u64>,
    /// `output-variables`, in order.
    pub output_variables: Vec<String>,
    /// Options given but not used, in file order, each once.
    pub ignored: Vec<String>,
    fields: Vec<(String, SxText)>,
    pub(crate) source: Arc<Source>,
}

/// The options this import uses.
pub const USED_OPTIONS: &[&str] = &[
    "system",
    "initially",
    "forbidden",
    "time-horizon",
    "sampling-time",
    "iter-max",
    "output-variables",
];

impl SxConfig {
    /// Reads `.cfg` text; `name` is the file name for errors.
    pub fn parse(name: &str, text: &str) -> Result<SxConfig, SxError> {
        let source = Source::new(name, text.to_string());
        let fields = lines(&source)?;
        let mut cfg = SxConfig {
            system: None,
            initially: None,
            forbidden: None,
            time_horizon: None,
            sampling_time: None,
            iter_max: None,
            output_variables: Vec::new(),
            ignored: Vec::new(),
            fields: Vec::new(),
            source: source.clone(),
        };
        for (key, value) in fields {
            let used = USED_OPTIONS.contains(&key.as_str());
            if !used {
                // SpaceEx's own options (and those of a `[section]`) may be
                // given more than once (`directions`); none is read here.
                if !cfg.ignored.contains(&key) {
                    cfg.ignored.push(key.clone());
                }
                continue;
            }
            if let Some((_, first)) = cfg.fields.iter().find(|(k, _)| *k == key) {
                let line = source.position(first.file_offset(0)).line;
                return Err(SxErrorKind::Cfg {
                    reason: format!("`{key}` is given twice (first on line {line})"),
                }
                .at(&source, value.file_offset(0), key));
            }
            let v = value.as_str();
            let bad = |reason: String| {
                SxErrorKind::Cfg { reason }.at(&source, value.file_offset(0), key.clone())
            };
            match key.as_str() {
                "system" => {
                    if v.is_empty() {
                        return Err(bad("the value is empty".to_string()));
                    }
                    cfg.system = Some(v.to_string());
                }
                // `forbidden = ""`: no forbidden set (and no initial
                // constraint for an empty `initially`).
                "initially" | "forbidden" if v.trim().is_empty() => {}
                "initially" => cfg.initially = Some(value.clone()),
                "forbidden" => cfg.forbidden = Some(value.clone()),
                "time-horizon" | "sampling-time" => {
                    let x: f64 = v
                        .parse()
                        .ok()
                        .filter(|x: &f64| x.is_finite() && *x > 0.0)
                        .ok_or_else(|| bad(format!("{v:?} is not a finite positive number")))?;
                    if key == "time-horizon" {
                        cfg.time_horizon = Some(x);
                    } else {
                        cfg.sampling_time = Some(x);
                    }
                }
                "iter-max" => {
                    let n: i64 = v
                        .parse()
                        .ok()
                        .filter(|n| *n >= -1)
                        .ok_or_else(|| bad(format!("{v:?} is not an integer >= -1")))?;
                    cfg.iter_max = u64::try_from(n).ok();
                }
                "output-variables" => {
                    for item in output_items(v) {
                        // SpaceEx's plot range `x1[0,25]` is not used here.
                        let (name, range) = match item.find('[') {
                            Some(k) if item.ends_with(']') => (item[..k].trim(), true),
                            _ => (item, false),
                        };
                        if !is_sx_path(name) {
                            return Err(bad(format!("{item:?} is not a variable name")));
                        }
                        let what = "output-variables ranges".to_string();
                        if range && !cfg.ignored.contains(&what) {
                            cfg.ignored.push(what);
                        }
                        if !cfg.output_variables.iter().any(|o| o == name) {
                            cfg.output_variables.push(name.to_string());
                        }
                    }
                }
                _ => unreachable!("only used options get here"),
            }
            if !((key == "initially" || key == "forbidden") && v.trim().is_empty()) {
                cfg.fields.push((key, value));
            }
        }
        Ok(cfg)
    }

    /// Reads the `.cfg` file at `path`.
    pub fn load(path: &std::path::Path) -> Result<SxConfig, SxError> {
        let name = path.display().to_string();
        let text = super::read_text(path)?;
        SxConfig::parse(&name, &text)
    }

    /// The file name.
    pub fn file(&self) -> &str {
        self.source.name()
    }

    /// The error `kind` at option `key` (at the start of the file when the
    /// option is absent).
    pub(crate) fn error(&self, key: &str, kind: SxErrorKind) -> SxError {
        let offset = self.value_of(key).map_or(0, |t| t.file_offset(0));
        kind.at(&self.source, offset, key)
    }

    /// The text of option `key`, if given.
    pub(crate) fn value_of(&self, key: &str) -> Option<&SxText> {
        self.fields.iter().find(|(k, _)| k == key).map(|(_, v)| v)
    }
}

/// The items of an `output-variables` value: split at commas and white
/// space outside brackets (`x1[0,25], t`).
fn output_items(v: &str) -> Vec<&str> {
    let mut out = Vec::new();
    let mut depth = 0i32;
    let mut start = 0;
    for (i, c) in v.char_indices() {
        match c {
            '[' => depth += 1,
            ']' => depth -= 1,
            ',' | ' ' | '\t' | '\n' | '\r' if depth <= 0 => {
                out.push(&v[start..i]);
                start = i + 1;
            }
            _ => {}
        }
    }
    out.push(&v[start..]);
    out.into_iter().filter(|s| !s.trim().is_empty()).collect()
}

/// A name or a dotted path of names (`osc.osci.y`).
pub(crate) fn is_sx_path(s: &str) -> bool {
    s.split('.').all(is_sx_name)
}

/// The `key = value` pairs of `source`, in order; the keys of a
/// `[section]` (SpaceEx's `[nonlinear]`) come as `section.key`, and a
/// section with no key as `[section]`.
fn lines(source: &Source) -> Result<Vec<(String, SxText)>, SxError> {
    let text = source.text();
    let bytes = text.as_bytes();
    let mut out = Vec::new();
    let mut i = 0;
    let eol = |from: usize| text[from..].find('\n').map_or(text.len(), |k| from + k);
    let err = |offset: usize, reason: String| SxErrorKind::Cfg { reason }.at(source, offset, "");
    let mut section: Option<(String, usize, bool)> = None;
    while i < text.len() {
        if bytes[i].is_ascii_whitespace() {
            i += 1;
            continue;
        }
        if text[i..].starts_with('#') || text[i..].starts_with("//") {
            i = eol(i);
            continue;
        }
        let end = eol(i);
        let line = text[i..end].trim();
        if line.starts_with('[') && line.ends_with(']') {
            if let Some((name, at, false)) = section.take() {
                out.push((format!("[{name}]"), SxText::verbatim("", at)));
            }
            section = Some((line[1..line.len() - 1].trim().to_string(), i, false));
            i = end;
            continue;
        }
        let Some(eq) = text[i..end].find('=').map(|k| i + k) else {
            return Err(err(
                i,
                format!("expected `key = value`, found {:?}", text[i..end].trim()),
            ));
        };
        let key = text[i..eq].trim();
        if key.is_empty()
            || !key
                .chars()
                .all(|c| c.is_ascii_alphanumeric() || c == '-' || c == '_' || c == '.')
        {
            return Err(err(i, format!("{key:?} is not an option name")));
        }
        let mut j = eq + 1;
        while j < text.len() && (bytes[j] == b' ' || bytes[j] == b'\t') {
            j += 1;
        }
        let value;
        if bytes.get(j) == Some(&b'"') {
            let Some(close) = text[j + 1..].find('"').map(|k| j + 1 + k) else {
                return Err(err(j, format!("the quote of `{key}` is not closed")));
            };
            value = SxText::verbatim(&text[j + 1..close], j + 1).trimmed();
            let rest_end = eol(close + 1);
            let rest = text[close + 1..rest_end].trim();
            if !(rest.is_empty() || rest.starts_with('#') || rest.starts_with("//")) {
                return Err(err(
                    close + 1,
                    format!("unexpected {rest:?} after the quoted value of `{key}`"),
                ));
            }
            i = rest_end;
        } else {
            let mut stop = end;
            for marker in ["#", "//"] {
                if let Some(k) = text[j..end].find(marker) {
                    stop = stop.min(j + k);
                }
            }
            value = SxText::verbatim(&text[j..stop], j).trimmed();
            i = end;
        }
        match &mut section {
            Some((name, _, seen)) => {
                *seen = true;
                out.push((format!("{name}.{key}"), value));
            }
            None => out.push((key.to_string(), value)),
        }
    }
    if let Some((name, at, false)) = section {
        out.push((format!("[{name}]"), SxText::verbatim("", at)));
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn reads_the_options_it_uses_and_lists_the_others_once() {
        let cfg = SxConfig::parse(
            "b.cfg",
            "# analysis options\nsystem = \"system\"\ninitially = \"10<=x<=10.2 &\n v==0\"\n\
             scenario = \"supp\"\nsampling-time = 0.1\ntime-horizon = 40 # seconds\n\
             iter-max = -1\noutput-variables = \"x, v,x\"\nrel-err = 1.0e-12\n",
        )
        .unwrap();
        assert_eq!(cfg.system.as_deref(), Some("system"));
        assert_eq!(
            cfg.initially.as_ref().map(SxText::as_str),
            Some("10<=x<=10.2 &\n v==0")
        );
        assert_eq!(cfg.time_horizon, Some(40.0));
        assert_eq!(cfg.sampling_time, Some(0.1));
        assert_eq!(cfg.iter_max, None);
        assert_eq!(cfg.output_variables, vec!["x", "v"]);
        assert_eq!(cfg.ignored, vec!["scenario", "rel-err"]);
        assert_eq!(cfg.forbidden, None);
    }

    #[test]
    fn spaceex_options_it_does_not_use_are_accepted_in_every_form() {
        let cfg = SxConfig::parse(
            "o.cfg",
            "system = sys\ndirections = box\ndirections = oct\nzono.nTaylor = 4\n\
             forbidden = \"\"\noutput-variables = \"x1[0,25], osc.osci.y t\"\n\
             [nonlinear]\nlinearization = 0.1\n[empty]\n",
        )
        .unwrap();
        assert_eq!(cfg.forbidden, None);
        assert!(cfg.value_of("forbidden").is_none());
        assert_eq!(cfg.output_variables, vec!["x1", "osc.osci.y", "t"]);
        assert_eq!(
            cfg.ignored,
            vec![
                "directions",
                "zono.nTaylor",
                "output-variables ranges",
                "nonlinear.linearization",
                "[empty]"
            ]
        );
        // A used option twice is still an error.
        let e = SxConfig::parse("o.cfg", "forbidden = \"x >= 1\"\nforbidden = \"x >= 2\"\n")
            .unwrap_err();
        assert!(e.to_string().contains("given twice"), "{e}");
    }

    #[test]
    fn errors_name_the_line_and_the_option() {
        let e = SxConfig::parse("c.cfg", "system = s\n\ntime-horizon = -3\n").unwrap_err();
        assert_eq!(
            e.to_string(),
            "c.cfg:3:16: time-horizon: \"-3\" is not a finite positive number"
        );
        let e = SxConfig::parse("c.cfg", "system = a\nsystem = b\n").unwrap_err();
        assert_eq!(
            e.to_string(),
            "c.cfg:2:10: system: `system` is given twice (first on line 1)"
        );
        let e = SxConfig::parse("c.cfg", "initially = \"x == 1\n").unwrap_err();
        assert!(e.to_string().starts_with("c.cfg:1:13: "), "{e}");
        let e = SxConfig::parse("c.cfg", "just words\n").unwrap_err();
        assert!(e.to_string().contains("expected `key = value`"), "{e}");
        let e = SxConfig::parse("c.cfg", "iter-max = 2.5").unwrap_err();
        assert!(e.to_string().contains("not an integer"), "{e}");
    }
}
