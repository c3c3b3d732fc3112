//! SpaceEx (SX) interchange: the XML model format (version 0.2) and its
//! `.cfg`, read with positions for errors, flattened into one automaton and
//! bound into a [`Model`] (a front end of
//! [`system`](crate::system)); and a model written back as SX.
//!
//! | module | what it is |
//! |---|---|
//! | [`component`] | the SX component model: base components (params, locations with invariant and flow, transitions with guard, assignment, label, `asap`), network components (binds with maps) |
//! | `read` | XML to the component model (`roxmltree`, which keeps byte positions) |
//! | [`flatten`] | the system component's binds instantiated and composed in parallel, with label synchronisation |
//! | [`cfg`](mod@cfg) | the `.cfg`: `system`, `initially`, `forbidden`, `time-horizon`, `sampling-time`, `iter-max`, `output-variables` |
//! | `bind` | the flattened system's names bound to the system's variables and folded constants: a [`System`](crate::system::System) |
//! | `problem` | the `.cfg`'s `initially` and `forbidden` as [`Region`]s |
//! | `source` | byte offsets to line and column, through XML entities |
//! | [`error`] | one error naming file, line, column and element |
//!
//! ```
//! use hybrid_automaton::sx::SxFile;
//!
//! let xml = r#"<?xml version="1.0"?>
//! <sspaceex version="0.2" math="SpaceEx">
//!   <component id="clock">
//!     <param name="t" type="real" local="false" d1="1" d2="1" dynamics="any"/>
//!     <location id="1" name="running"><flow>t' == 1</flow></location>
//!   </component>
//! </sspaceex>"#;
//! let file = SxFile::parse("clock.xml", xml).unwrap();
//! let flat = file.flatten(None).unwrap();
//! assert_eq!(flat.locations[0].name, "running");
//! assert_eq!(flat.variables[0].name, "t");
//! ```

mod bind;
pub mod cfg;
pub mod component;
pub mod error;
mod export;
pub(crate) mod expr;
pub mod flatten;
mod problem;
mod read;
mod source;

pub use cfg::SxConfig;
pub use component::SxDocument;
pub use error::{SxError, SxErrorKind};
pub use export::ExportError;
pub use flatten::FlatSystem;
pub use source::{Position, SxText};

use crate::system::{Model, Problem, Region};
use source::Source;
use std::collections::{BTreeSet, VecDeque};
use std::path::Path;
use std::sync::Arc;

impl Model {
    /// Imports the system of `file` (named by `system`, else by the
    /// `.cfg`, else the one component no other binds) with the analysis of
    /// `cfg`.
    ///
    /// Only the product locations reachable in the graph from the initial
    /// ones are kept (every location is initial without `initially`).
    /// Constants without a value that `initially` fixes to one value
    /// (`Tmax == 50`) are folded like those a bind maps to a number.
    ///
    /// # Errors
    ///
    /// An [`SxError`]: no component can be taken as the system, a bind names
    /// what the component does not declare, an expression does not parse or is
    /// not one the system can run (e.g. a non-affine reset it cannot read), or
    /// the `.cfg` names what the system does not have.
    pub fn import(
        file: &SxFile,
        cfg: Option<&SxConfig>,
        system: Option<&str>,
    ) -> Result<Model, SxError> {
        let flat = file.flatten_for(cfg, system)?;
        let doc = &file.document;
        let raw = |key: &str| match cfg {
            Some(c) => problem::raw_regions(c, key, &flat, doc),
            None => Ok(None),
        };
        let initially = raw("initially")?;
        let forbidden = raw("forbidden")?;
        let fixed = problem::pinned(&flat, initially.as_deref());
        let initial: BTreeSet<usize> = (0..flat.locations.len())
            .filter(|&l| {
                initially
                    .as_ref()
                    .is_none_or(|rs| rs.iter().any(|r| r.admits(&flat.locations[l].parts)))
            })
            .collect();
        if initial.is_empty()
            && let Some(cfg) = cfg
        {
            return Err(cfg.error(
                "initially",
                SxErrorKind::Cfg {
                    reason: "the initial set is empty (no location of the system satisfies it)"
                        .to_string(),
                },
            ));
        }
        let keep = reachable(&flat, &initial);
        let (system, var_map) = bind::build(&bind::Context {
            source: &file.source,
            doc,
            flat: &flat,
            fixed: &fixed,
            keep: &keep,
            initial: &initial,
        })?;
        let regions = |raw: Option<Vec<problem::RawRegion>>| -> Vec<Region> {
            raw.unwrap_or_default()
                .iter()
                .filter_map(|r| problem::region(r, &flat, &keep, &var_map, &fixed))
                .filter(|r| !r.modes.is_empty())
                .collect()
        };
        let initial_regions = match initially {
            None => vec![Region {
                modes: (0..system.modes.len()).collect(),
                constraints: Vec::new(),
            }],
            some => regions(some),
        };
        let mut output_variables = Vec::new();
        if let Some(c) = cfg {
            for dotted in &c.output_variables {
                let name = &problem::resolve_dotted(&flat, dotted)
                    .map_err(|reason| c.error("output-variables", SxErrorKind::Cfg { reason }))?;
                let i = system.variable(name).ok_or_else(|| {
                    c.error(
                        "output-variables",
                        SxErrorKind::Cfg {
                            reason: format!(
                                "`{name}` is not a variable of the system (its variables: {})",
                                system.variables.join(", ")
                            ),
                        },
                    )
                })?;
                output_variables.push(i);
            }
        }
        if output_variables.is_empty() {
            output_variables = (0..system.variables.len()).collect();
        }
        let mut ignored: Vec<String> = cfg.map(|c| c.ignored.clone()).unwrap_or_default();
        ignored.extend(
            flat.ignored
                .iter()
                .map(|a| format!("transition attribute `{a}`")),
        );
        let problem = Problem {
            initial: initial_regions,
            forbidden: regions(forbidden),
            time_horizon: cfg.and_then(|c| c.time_horizon),
            sampling_time: cfg.and_then(|c| c.sampling_time),
            iter_max: cfg.and_then(|c| c.iter_max),
            output_variables,
            ignored,
        };
        Ok(Model {
            system,
            problem,
            decisions: Vec::new(),
        })
    }

    /// Reads the SX file `xml` and, if given, the `.cfg` `cfg`, and
    /// imports them (see [`Model::import`]).
    ///
    /// # Examples
    ///
    /// ```
    /// use hybrid_automaton::system::Model;
    /// use std::path::Path;
    ///
    /// let dir = Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/../spec/sx"));
    /// let model = Model::load(&dir.join("thermostat.xml"), Some(&dir.join("thermostat.cfg")), None).unwrap();
    /// let names: Vec<&str> = model.system.modes.iter().map(|m| m.name.as_str()).collect();
    /// assert_eq!(names, ["heating", "idle"]);
    /// ```
    ///
    /// # Errors
    ///
    /// An [`SxError`] with the file and the place: a file cannot be read, is not
    /// SX XML or not a `.cfg`, or the import refuses it (see [`Model::import`]).
    pub fn load(xml: &Path, cfg: Option<&Path>, system: Option<&str>) -> Result<Model, SxError> {
        let file = SxFile::load(xml)?;
        let cfg = cfg.map(SxConfig::load).transpose()?;
        Model::import(&file, cfg.as_ref(), system)
    }
}

/// The product locations reachable in the graph from `initial`, ascending.
fn reachable(flat: &FlatSystem, initial: &BTreeSet<usize>) -> Vec<usize> {
    let mut next = vec![Vec::new(); flat.locations.len()];
    for t in &flat.transitions {
        next[t.source].push(t.target);
    }
    let mut seen = initial.clone();
    let mut queue: VecDeque<usize> = initial.iter().copied().collect();
    while let Some(l) = queue.pop_front() {
        for &t in &next[l] {
            if seen.insert(t) {
                queue.push_back(t);
            }
        }
    }
    seen.into_iter().collect()
}

/// An SX model file, read into its components.
#[derive(Debug, Clone)]
pub struct SxFile {
    /// Its components.
    pub document: SxDocument,
    source: Arc<Source>,
}

impl SxFile {
    /// Reads SX XML text; `name` is the file name for errors.
    pub fn parse(name: &str, text: &str) -> Result<SxFile, SxError> {
        let source = Source::new(name, text.to_string());
        let document = read::read(&source)?;
        Ok(SxFile { document, source })
    }

    /// Reads the SX file at `path`.
    pub fn load(path: &Path) -> Result<SxFile, SxError> {
        let text = read_text(path)?;
        SxFile::parse(&path.display().to_string(), &text)
    }

    /// The file name.
    pub fn file(&self) -> &str {
        self.source.name()
    }

    /// The system component: `name` if given; otherwise the one component
    /// that no other binds.
    pub fn system(&self, name: Option<&str>) -> Result<usize, SxError> {
        let comps = &self.document.components;
        let missing = |name: &str| {
            SxErrorKind::MissingSystem {
                name: name.to_string(),
                declared: self.document.ids(),
            }
            .at(&self.source, 0, "")
        };
        if let Some(name) = name {
            return comps
                .iter()
                .position(|c| c.id == name)
                .ok_or_else(|| missing(name));
        }
        let bound: Vec<&str> = comps
            .iter()
            .filter_map(|c| match &c.body {
                component::Body::Network { binds } => Some(binds),
                component::Body::Base { .. } => None,
            })
            .flatten()
            .map(|b| b.component.as_str())
            .collect();
        let roots: Vec<usize> = (0..comps.len())
            .filter(|&i| !bound.contains(&comps[i].id.as_str()))
            .collect();
        match roots.as_slice() {
            [one] => Ok(*one),
            [] => Err(missing("")),
            many => Err(SxErrorKind::MissingSystem {
                name: String::new(),
                declared: format!(
                    "{}; several components are bound by no other ({}), so name one \
                     with the .cfg's `system` or --system",
                    self.document.ids(),
                    many.iter()
                        .map(|&i| comps[i].id.as_str())
                        .collect::<Vec<_>>()
                        .join(", ")
                ),
            }
            .at(&self.source, 0, "")),
        }
    }

    /// Flattens the system named by `system` (`--system`), else by the
    /// `.cfg`'s `system`, else the one component no other binds.
    pub fn flatten_for(
        &self,
        cfg: Option<&SxConfig>,
        system: Option<&str>,
    ) -> Result<FlatSystem, SxError> {
        match (system, cfg.and_then(|c| c.system.as_deref())) {
            (None, Some(name)) => {
                let cfg = cfg.expect("a cfg names the system");
                let s = self
                    .document
                    .components
                    .iter()
                    .position(|c| c.id == name)
                    .ok_or_else(|| {
                        cfg.error(
                            "system",
                            SxErrorKind::MissingSystem {
                                name: name.to_string(),
                                declared: format!("in {}: {}", self.file(), self.document.ids()),
                            },
                        )
                    })?;
                flatten::flatten(&self.document, &self.source, s)
            }
            _ => self.flatten(system),
        }
    }

    /// Flattens the system component (see [`SxFile::system`]).
    pub fn flatten(&self, system: Option<&str>) -> Result<FlatSystem, SxError> {
        let s = self.system(system)?;
        flatten::flatten(&self.document, &self.source, s)
    }
}

/// The text of `path`: UTF-8, or else read as ISO-8859-1 (which SpaceEx
/// writes in its XML declaration), byte by byte.
pub(crate) fn read_text(path: &Path) -> Result<String, SxError> {
    let bytes = std::fs::read(path).map_err(|e| {
        let reason = e.to_string();
        SxError::new(
            &path.display().to_string(),
            None,
            "",
            SxErrorKind::Io { reason },
        )
    })?;
    Ok(match String::from_utf8(bytes) {
        Ok(s) => s,
        Err(e) => e.into_bytes().into_iter().map(char::from).collect(),
    })
}
