//! Reading SX XML (version 0.2) into the [component model](super::component),
//! with `roxmltree`, which keeps the byte range of every node so that each
//! error names its line and column.

use super::component::{
    Bind, Body, Component, Location, Map, MapValue, Param, ParamKind, SxDocument, Transition,
};
use super::error::{SxError, SxErrorKind};
use super::source::{Position, Source, SxText};
use roxmltree::{Node, ParsingOptions};

/// At most this many XML nodes are read (a guard against a file that would
/// take all memory).
pub const MAX_XML_NODES: u32 = 1_000_000;

/// Reads the SX document in `source`.
pub(crate) fn read(source: &Source) -> Result<SxDocument, SxError> {
    let options = ParsingOptions {
        allow_dtd: false,
        nodes_limit: MAX_XML_NODES,
        ..ParsingOptions::default()
    };
    let doc = roxmltree::Document::parse_with_options(source.text(), options).map_err(|e| {
        let p = e.pos();
        let at = Position {
            line: p.row as usize,
            column: p.col as usize,
        };
        let reason = e.to_string();
        SxError::new(source.name(), Some(at), "", SxErrorKind::Xml { reason })
    })?;
    let r = Reader { source };
    let root = doc.root_element();
    if root.tag_name().name() != "sspaceex" {
        return Err(r.structure(
            root,
            format!(
                "the root element is <{}>, not <sspaceex>",
                root.tag_name().name()
            ),
        ));
    }
    if let Some(v) = root.attribute("version")
        && v.trim() != "0.2"
    {
        return Err(SxErrorKind::Unsupported {
            what: format!("SX version {v:?} (this reads version 0.2)"),
        }
        .at(source, root.range().start, "<sspaceex>"));
    }
    if let Some(m) = root.attribute("math")
        && !m.trim().eq_ignore_ascii_case("spaceex")
    {
        return Err(SxErrorKind::Unsupported {
            what: format!("math {m:?} (this reads math=\"SpaceEx\")"),
        }
        .at(source, root.range().start, "<sspaceex>"));
    }
    let mut components: Vec<Component> = Vec::new();
    for child in r.elements(root)? {
        if child.tag_name().name() != "component" {
            return Err(r.unexpected(child, "<sspaceex>"));
        }
        let c = r.component(child)?;
        if components.iter().any(|d| d.id == c.id) {
            return Err(SxErrorKind::Duplicate {
                kind: "component",
                name: c.id,
            }
            .at(source, child.range().start, r.describe(child)));
        }
        components.push(c);
    }
    Ok(SxDocument { components })
}

struct Reader<'s> {
    source: &'s Source,
}

impl Reader<'_> {
    /// `<tag a="…" b="…">` with the attributes that identify the element.
    fn describe(&self, n: Node) -> String {
        let tag = n.tag_name().name();
        let keys: &[&str] = match tag {
            "component" => &["id"],
            "param" => &["name"],
            "location" => &["id", "name"],
            "transition" => &["source", "target"],
            "bind" => &["component", "as"],
            "map" => &["key"],
            _ => &[],
        };
        let mut s = format!("<{tag}");
        for k in keys {
            if let Some(v) = n.attribute(*k) {
                s.push_str(&format!(" {k}={v:?}"));
            }
        }
        s.push('>');
        s
    }

    fn structure(&self, n: Node, reason: String) -> SxError {
        SxErrorKind::Structure { reason }.at(self.source, n.range().start, self.describe(n))
    }

    fn unexpected(&self, n: Node, parent: &str) -> SxError {
        self.structure(
            n,
            format!("unexpected element <{}> in {parent}", n.tag_name().name()),
        )
    }

    /// The child elements of `n`; text other than white space is refused.
    fn elements<'a, 'i>(&self, n: Node<'a, 'i>) -> Result<Vec<Node<'a, 'i>>, SxError> {
        let mut out = Vec::new();
        for c in n.children() {
            if c.is_element() {
                out.push(c);
            } else if c.is_text() && !c.text().unwrap_or("").trim().is_empty() {
                return Err(SxErrorKind::Structure {
                    reason: format!("unexpected text {:?}", c.text().unwrap_or("").trim()),
                }
                .at(self.source, c.range().start, self.describe(n)));
            }
        }
        Ok(out)
    }

    /// A required, non-blank attribute.
    fn required(&self, n: Node, name: &str) -> Result<String, SxError> {
        match n.attribute(name) {
            Some(v) if !v.trim().is_empty() => Ok(v.trim().to_string()),
            _ => Err(self.structure(n, format!("attribute `{name}` is missing or empty"))),
        }
    }

    /// A boolean attribute (`true`/`false`, any case), `false` if absent.
    fn flag(&self, n: Node, name: &str) -> Result<bool, SxError> {
        match n.attribute(name).map(str::trim) {
            None => Ok(false),
            Some(v) if v.eq_ignore_ascii_case("true") => Ok(true),
            Some(v) if v.eq_ignore_ascii_case("false") => Ok(false),
            Some(v) => {
                Err(self.structure(n, format!("attribute `{name}` is {v:?}, not true or false")))
            }
        }
    }

    /// The character data of `n`, with file offsets.
    fn text(&self, n: Node) -> SxText {
        let mut out: Option<SxText> = None;
        for c in n.children().filter(|c| c.is_text()) {
            let range = c.range();
            let raw = self.source.text().get(range.clone()).unwrap_or("");
            let piece = SxText::from_xml(raw, range.start, c.text().unwrap_or(""));
            match &mut out {
                None => out = Some(piece),
                Some(t) => t.append(&piece),
            }
        }
        out.unwrap_or_else(|| SxText::verbatim("", n.range().end))
            .trimmed()
    }

    fn component(&self, n: Node) -> Result<Component, SxError> {
        let id = self.required(n, "id")?;
        let mut params: Vec<Param> = Vec::new();
        let mut locations = Vec::new();
        let mut transitions = Vec::new();
        let mut binds: Vec<Bind> = Vec::new();
        for c in self.elements(n)? {
            match c.tag_name().name() {
                "param" => {
                    let p = self.param(c)?;
                    if params.iter().any(|q| q.name == p.name) {
                        return Err(SxErrorKind::Duplicate {
                            kind: "param",
                            name: p.name,
                        }
                        .at(self.source, c.range().start, self.describe(c)));
                    }
                    params.push(p);
                }
                "location" => locations.push((self.location(c)?, c)),
                "transition" => transitions.push(self.transition(c)?),
                "bind" => {
                    let b = self.bind(c)?;
                    if binds.iter().any(|d| d.name == b.name) {
                        return Err(SxErrorKind::Duplicate {
                            kind: "bind",
                            name: b.name,
                        }
                        .at(self.source, c.range().start, self.describe(c)));
                    }
                    binds.push(b);
                }
                t if LAYOUT.contains(&t) => {}
                _ => return Err(self.unexpected(c, &self.describe(n))),
            }
        }
        let base = !(locations.is_empty() && transitions.is_empty());
        if base && !binds.is_empty() {
            return Err(self.structure(
                n,
                "a component has either locations and transitions (a base component) or binds \
                 (a network component), not both"
                    .to_string(),
            ));
        }
        let body = if binds.is_empty() {
            for (i, (l, node)) in locations.iter().enumerate() {
                for (m, _) in &locations[..i] {
                    let kind = if m.id == l.id {
                        "location id"
                    } else if m.name == l.name {
                        "location name"
                    } else {
                        continue;
                    };
                    let name = if m.id == l.id { &l.id } else { &l.name };
                    return Err(SxErrorKind::Duplicate {
                        kind,
                        name: name.clone(),
                    }
                    .at(self.source, node.range().start, self.describe(*node)));
                }
            }
            let locations: Vec<Location> = locations.into_iter().map(|(l, _)| l).collect();
            for t in &transitions {
                for end in [&t.source, &t.target] {
                    if !locations.iter().any(|l| &l.id == end) {
                        return Err(SxErrorKind::UnknownLocation {
                            id: end.clone(),
                            component: id.clone(),
                        }
                        .at(
                            self.source,
                            t.offset,
                            format!("<transition source={:?} target={:?}>", t.source, t.target),
                        ));
                    }
                }
            }
            Body::Base {
                locations,
                transitions,
            }
        } else {
            Body::Network { binds }
        };
        Ok(Component {
            id,
            offset: n.range().start,
            params,
            body,
        })
    }

    fn param(&self, n: Node) -> Result<Param, SxError> {
        let name = self.required(n, "name")?;
        if !is_sx_name(&name) || RESERVED.contains(&name.as_str()) {
            return Err(self.structure(
                n,
                format!(
                    "param name {name:?} is not an identifier ([A-Za-z_][A-Za-z0-9_]*, not {})",
                    RESERVED.join(", ")
                ),
            ));
        }
        let ty = self.required(n, "type")?;
        let kind = match ty.to_ascii_lowercase().as_str() {
            "label" => ParamKind::Label,
            "real" => {
                for d in ["d1", "d2"] {
                    if let Some(v) = n.attribute(d)
                        && v.trim() != "1"
                    {
                        return Err(SxErrorKind::Unsupported {
                            what: format!("{d}={v:?}: only scalar params (d1=\"1\" d2=\"1\")"),
                        }
                        .at(self.source, n.range().start, self.describe(n)));
                    }
                }
                let dynamics = n.attribute("dynamics").unwrap_or("any").trim();
                match dynamics.to_ascii_lowercase().as_str() {
                    "any" => ParamKind::Variable {
                        controlled: match n.attribute("controlled") {
                            None => None,
                            Some(_) => Some(self.flag(n, "controlled")?),
                        },
                    },
                    "const" => ParamKind::Constant,
                    _ => {
                        return Err(SxErrorKind::Unsupported {
                            what: format!("dynamics {dynamics:?} (this reads any and const)"),
                        }
                        .at(self.source, n.range().start, self.describe(n)));
                    }
                }
            }
            _ => {
                return Err(SxErrorKind::Unsupported {
                    what: format!("param type {ty:?} (this reads real and label)"),
                }
                .at(self.source, n.range().start, self.describe(n)));
            }
        };
        Ok(Param {
            name,
            offset: n.range().start,
            kind,
            local: self.flag(n, "local")?,
        })
    }

    /// Reads the text of `child`, an expression element of `n` (a guard, a
    /// flow…), into `slot`; a second one is refused.
    fn expression(&self, n: Node, child: Node, slot: &mut Option<SxText>) -> Result<(), SxError> {
        if slot.is_some() {
            return Err(self.structure(
                child,
                format!(
                    "{} has two <{}> elements",
                    self.describe(n),
                    child.tag_name().name()
                ),
            ));
        }
        if let Some(e) = child.children().find(|c| c.is_element()) {
            return Err(self.unexpected(e, &format!("<{}>", child.tag_name().name())));
        }
        *slot = Some(self.text(child));
        Ok(())
    }

    fn location(&self, n: Node) -> Result<Location, SxError> {
        let id = self.required(n, "id")?;
        let name = self.required(n, "name")?;
        let mut invariant = None;
        let mut flow = None;
        for c in self.elements(n)? {
            match c.tag_name().name() {
                "invariant" => self.expression(n, c, &mut invariant)?,
                "flow" => self.expression(n, c, &mut flow)?,
                t if LAYOUT.contains(&t) => {}
                _ => return Err(self.unexpected(c, &self.describe(n))),
            }
        }
        // An empty `<invariant></invariant>` is `true`; an empty flow
        // gives no derivative (every variable is a free input there).
        Ok(Location {
            id,
            name,
            offset: n.range().start,
            invariant: invariant.filter(|t| !t.as_str().is_empty()),
            flow: flow.filter(|t| !t.as_str().is_empty()),
        })
    }

    fn transition(&self, n: Node) -> Result<Transition, SxError> {
        let source = self.required(n, "source")?;
        let target = self.required(n, "target")?;
        let mut label = None;
        let mut guard = None;
        let mut assignment = None;
        for c in self.elements(n)? {
            match c.tag_name().name() {
                "label" => {
                    let mut slot = None;
                    self.expression(n, c, &mut slot)?;
                    if label.is_some() {
                        return Err(self.structure(c, "two <label> elements".to_string()));
                    }
                    let t = slot.unwrap_or_else(|| SxText::plain(""));
                    if !is_sx_name(t.as_str()) {
                        return Err(self
                            .structure(c, format!("label {:?} is not an identifier", t.as_str())));
                    }
                    label = Some((t.as_str().to_string(), t.file_offset(0)));
                }
                "guard" => self.expression(n, c, &mut guard)?,
                "assignment" => self.expression(n, c, &mut assignment)?,
                t if LAYOUT.contains(&t) => {}
                _ => return Err(self.unexpected(c, &self.describe(n))),
            }
        }
        let priority = match n.attribute("priority") {
            None => None,
            Some(p) => Some(p.trim().parse::<i32>().map_err(|_| {
                self.structure(n, format!("attribute `priority` is {p:?}, not an integer"))
            })?),
        };
        let mut ignored = Vec::new();
        for a in ["timedriven", "bezier"] {
            if self.flag(n, a)? {
                ignored.push(a.to_string());
            }
        }
        Ok(Transition {
            source,
            target,
            offset: n.range().start,
            label,
            guard: guard.filter(|t| !t.as_str().is_empty()),
            assignment: assignment.filter(|t| !t.as_str().is_empty()),
            asap: self.flag(n, "asap")? || self.flag(n, "urgent")?,
            priority,
            ignored,
        })
    }

    fn bind(&self, n: Node) -> Result<Bind, SxError> {
        let component = self.required(n, "component")?;
        let name = self.required(n, "as")?;
        if !is_sx_name(&name) {
            return Err(self.structure(n, format!("instance name {name:?} is not an identifier")));
        }
        let mut maps: Vec<Map> = Vec::new();
        for c in self.elements(n)? {
            match c.tag_name().name() {
                "map" => {
                    let m = self.map(c)?;
                    if maps.iter().any(|d| d.key == m.key) {
                        return Err(SxErrorKind::Duplicate {
                            kind: "map key",
                            name: m.key,
                        }
                        .at(self.source, c.range().start, self.describe(c)));
                    }
                    maps.push(m);
                }
                t if LAYOUT.contains(&t) => {}
                _ => return Err(self.unexpected(c, &self.describe(n))),
            }
        }
        Ok(Bind {
            component,
            name,
            offset: n.range().start,
            maps,
        })
    }

    fn map(&self, n: Node) -> Result<Map, SxError> {
        let key = self.required(n, "key")?;
        let text = self.text(n);
        let v = text.as_str();
        let value = if v.is_empty() {
            return Err(SxErrorKind::MapToNothing {
                what: format!("key `{key}`"),
                reason: "the map is empty".to_string(),
            }
            .at(self.source, n.range().start, self.describe(n)));
        } else if is_sx_name(v) {
            MapValue::Param(v.to_string())
        } else {
            match v.parse::<f64>() {
                Ok(x) if x.is_finite() => MapValue::Number(x),
                _ => {
                    return Err(SxErrorKind::Structure {
                        reason: format!("map value {v:?} is neither a param name nor a number"),
                    }
                    .at(self.source, text.file_offset(0), self.describe(n)));
                }
            }
        };
        Ok(Map {
            key,
            value,
            offset: n.range().start,
        })
    }
}

/// Elements SpaceEx's model editor writes for the drawing (and notes),
/// which say nothing about the automaton: skipped with their content
/// wherever they stand in a location, transition, bind or component.
pub(crate) const LAYOUT: &[&str] = &[
    "note",
    "waypoints",
    "waypoint",
    "labelposition",
    "middlepoint",
    "position",
    "point",
    "bendpoints",
    "nail",
    "graphics",
];

/// Words of the SX expression grammar that cannot name a param.
pub(crate) const RESERVED: &[&str] = &["true", "false", "loc"];

/// `[A-Za-z_][A-Za-z0-9_]*`, the names of params, labels and instances.
pub(crate) fn is_sx_name(s: &str) -> bool {
    let mut chars = s.chars();
    matches!(chars.next(), Some(c) if c.is_ascii_alphabetic() || c == '_')
        && chars.all(|c| c.is_ascii_alphanumeric() || c == '_')
}
