//! URDF files: the serial chain between two links, read with roxmltree.
//!
//! Only what the kinematics needs is read: `<link name>`, and of every top-level `<joint>` its
//! name, type, `<origin xyz rpy>`, `<parent link>`, `<child link>`, `<axis xyz>`, `<limit>` and
//! `<mimic>`. Visual, collision, inertial, transmission and gazebo elements are ignored. Every
//! refusal names the URDF file and line, the element (`joint "panda_joint4"`) and the problem.

use std::collections::{HashMap, HashSet};
use std::path::Path;

use super::json::closest;

/// Largest URDF file read (the biggest of example-robot-data is about 1 MB).
pub const MAX_URDF_BYTES: u64 = 16 << 20;
/// Deepest nesting of elements read (a URDF nests three deep: robot, joint, origin); the XML
/// parser recurses per level, so deeper files are refused before it runs.
pub const MAX_URDF_DEPTH: usize = 256;

/// How a joint of the chain moves its child.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Motion {
    /// Turns about `axis` by q (`revolute` and `continuous`).
    Revolute,
    /// Slides along `axis` by q.
    Prismatic,
    /// Does not move: a constant transform.
    Fixed,
}

/// One joint of the chain, in the URDF's terms.
#[derive(Clone, Debug)]
pub struct ChainJoint {
    /// The URDF's joint name.
    pub name: String,
    /// How it moves.
    pub motion: Motion,
    /// `<origin xyz>`: the joint frame in the parent link's frame.
    pub xyz: [f64; 3],
    /// `<origin rpy>`: R = Rz(yaw) Ry(pitch) Rx(roll).
    pub rpy: [f64; 3],
    /// `<axis xyz>`, normalised (default x).
    pub axis: [f64; 3],
    /// `<limit lower upper>` (revolute and prismatic joints).
    pub range: Option<(f64, f64)>,
    /// `<limit velocity>`, if positive.
    pub velocity: Option<f64>,
}

/// The joints from the root link to the tip link, in order.
#[derive(Clone, Debug)]
pub struct Chain {
    /// The joints, root first.
    pub joints: Vec<ChainJoint>,
}

/// The URDF text of `path`: a regular file of at most [`MAX_URDF_BYTES`], in UTF-8.
pub fn read(path: &Path) -> Result<String, String> {
    let meta = std::fs::metadata(path).map_err(|e| format!("cannot read the URDF file: {e}"))?;
    if !meta.is_file() {
        return Err("the URDF file is not a regular file".to_string());
    }
    if meta.len() > MAX_URDF_BYTES {
        return Err(format!("the URDF file has {} bytes: larger than the limit of {MAX_URDF_BYTES}", meta.len()));
    }
    let bytes = std::fs::read(path).map_err(|e| format!("cannot read the URDF file: {e}"))?;
    String::from_utf8(bytes).map_err(|e| format!("the URDF file is not UTF-8 (byte {})", e.utf8_error().valid_up_to()))
}

/// A joint as written, before the chain is chosen.
struct Joint<'t> {
    node: roxmltree::Node<'t, 't>,
    name: &'t str,
    kind: &'t str,
    parent: &'t str,
    child: &'t str,
}

/// Which field of the model file a URDF problem belongs to, and the message.
pub type Refusal = (&'static str, String);

/// Parses `text` (the file `shown`) and returns the chain from `root` to `tip`. A refusal
/// names the model field it concerns: `urdf` (the file), `root` or `tip`.
pub fn chain(shown: &str, text: &str, root: &str, tip: &str) -> Result<Chain, Refusal> {
    let urdf = |m: String| ("urdf", m);
    if let Some(line) = too_deep(text, MAX_URDF_DEPTH) {
        return Err(urdf(format!("{shown}:{line}: elements nested more than {MAX_URDF_DEPTH} deep")));
    }
    let doc = roxmltree::Document::parse(text).map_err(|e| urdf(format!("{shown}: not well-formed XML: {e}")))?;
    let at = |node: roxmltree::Node, what: &str, message: String| {
        let line = doc.text_pos_at(node.range().start).row;
        format!("{shown}:{line}: {what}: {message}")
    };
    let robot = doc.root_element();
    if robot.tag_name().name() != "robot" {
        return Err(urdf(at(
            robot,
            &format!("<{}>", robot.tag_name().name()),
            "the root element must be <robot>".into(),
        )));
    }

    // Sets and maps, not lists: a URDF with 150,000 links is read in linear time.
    let mut links: Vec<&str> = Vec::new();
    let mut declared: HashSet<&str> = HashSet::new();
    for node in robot.children().filter(|n| n.has_tag_name("link")) {
        let name = node.attribute("name").ok_or_else(|| urdf(at(node, "<link>", "has no name".into())))?;
        if !declared.insert(name) {
            return Err(urdf(at(node, &format!("link \"{name}\""), "is declared twice".into())));
        }
        links.push(name);
    }
    let mut joints: Vec<Joint> = Vec::new();
    let mut seen = Seen { names: HashSet::new(), parent_of: HashMap::new() };
    for node in robot.children().filter(|n| n.has_tag_name("joint")) {
        let j = joint(node, &declared, &seen, &at).map_err(urdf)?;
        seen.names.insert(j.name);
        seen.parent_of.insert(j.child, j.name);
        joints.push(j);
    }
    chain_from(shown, links, joints, root, tip, &at)
}

/// The joints read so far: their names, and the joint each child link hangs from.
struct Seen<'t> {
    names: HashSet<&'t str>,
    parent_of: HashMap<&'t str, &'t str>,
}

/// The line of the first element nested deeper than `limit`, if one is: a scan of the tags
/// (comments, processing instructions, declarations and CDATA skipped, quoted attribute
/// values read over) that needs no recursion.
fn too_deep(text: &str, limit: usize) -> Option<usize> {
    let b = text.as_bytes();
    let (mut i, mut depth) = (0usize, 0usize);
    let skip_past =
        |from: usize, end: &[u8]| b[from..].windows(end.len()).position(|w| w == end).map(|p| from + p + end.len());
    while i < b.len() {
        if b[i] != b'<' {
            i += 1;
            continue;
        }
        if b[i..].starts_with(b"<!--") {
            i = skip_past(i + 4, b"-->").unwrap_or(b.len());
        } else if b[i..].starts_with(b"<![CDATA[") {
            i = skip_past(i + 9, b"]]>").unwrap_or(b.len());
        } else if b[i..].starts_with(b"<?") || b[i..].starts_with(b"<!") {
            i = skip_past(i + 2, b">").unwrap_or(b.len());
        } else if b[i..].starts_with(b"</") {
            depth = depth.saturating_sub(1);
            i = skip_past(i + 2, b">").unwrap_or(b.len());
        } else {
            // An opening tag: to its `>`, over quoted values; `/>` closes it at once.
            let start = i;
            let mut quote = None;
            i += 1;
            while i < b.len() {
                match (quote, b[i]) {
                    (None, b'"' | b'\'') => quote = Some(b[i]),
                    (Some(q), c) if c == q => quote = None,
                    (None, b'>') => break,
                    _ => {}
                }
                i += 1;
            }
            let closed = i > 0 && i < b.len() && b[i - 1] == b'/';
            if !closed {
                depth += 1;
                if depth > limit {
                    return Some(1 + b[..start].iter().filter(|&&c| c == b'\n').count());
                }
            }
            i += 1;
        }
    }
    None
}

/// One top-level `<joint>`: its name, type and links, which must be declared, and each link
/// the child of one joint at most.
fn joint<'t>(
    node: roxmltree::Node<'t, 't>,
    links: &HashSet<&str>,
    seen: &Seen<'t>,
    at: &dyn Fn(roxmltree::Node, &str, String) -> String,
) -> Result<Joint<'t>, String> {
    {
        let name = node.attribute("name").ok_or_else(|| at(node, "<joint>", "has no name".into()))?;
        let what = format!("joint \"{name}\"");
        if seen.names.contains(name) {
            return Err(at(node, &what, "is declared twice".into()));
        }
        let kind = node.attribute("type").ok_or_else(|| at(node, &what, "has no type".into()))?;
        let link_of = |tag: &str| -> Result<&str, String> {
            let element = child(node, tag).ok_or_else(|| at(node, &what, format!("has no <{tag}>")))?;
            let link = element.attribute("link").ok_or_else(|| at(element, &what, format!("<{tag}> has no link")))?;
            if !links.contains(link) {
                return Err(at(element, &what, format!("its {tag} link \"{link}\" is not declared")));
            }
            Ok(link)
        };
        let (parent, child) = (link_of("parent")?, link_of("child")?);
        if let Some(other) = seen.parent_of.get(child) {
            return Err(at(
                node,
                &what,
                format!("link \"{child}\" is already the child of joint \"{other}\" (a URDF is a tree)"),
            ));
        }
        Ok(Joint { node, name, kind, parent, child })
    }
}

/// The chain from `root` down to `tip`.
fn chain_from(
    shown: &str,
    links: Vec<&str>,
    joints: Vec<Joint>,
    root: &str,
    tip: &str,
    at: &dyn Fn(roxmltree::Node, &str, String) -> String,
) -> Result<Chain, Refusal> {
    let link_error = |role: &str, name: &str| {
        let hint = closest(name, &links).map_or(String::new(), |s| format!("; did you mean \"{s}\"?"));
        format!("{shown}: the {role} link \"{name}\" is not a link of the URDF{hint}")
    };
    if !links.contains(&root) {
        return Err(("root", link_error("root", root)));
    }
    if !links.contains(&tip) {
        return Err(("tip", link_error("tip", tip)));
    }
    if root == tip {
        return Err(("tip", format!("{shown}: the root and tip links are the same link \"{root}\"")));
    }

    // Up from the tip through each link's parent joint until the root.
    let parent_joint: HashMap<&str, &Joint> = joints.iter().map(|j| (j.child, j)).collect();
    let mut path: Vec<&Joint> = Vec::new();
    let mut on_path: HashSet<&str> = HashSet::new();
    let mut link = tip;
    while link != root {
        let Some(joint) = parent_joint.get(link) else {
            return Err(("tip", format!(
                "{shown}: the tip link \"{tip}\" is not below the root link \"{root}\" (going up from the tip ends at \"{link}\")"
            )));
        };
        if !on_path.insert(joint.name) {
            return Err((
                "urdf",
                at(joint.node, &format!("joint \"{}\"", joint.name), "closes a cycle of links".into()),
            ));
        }
        path.push(joint);
        link = joint.parent;
    }
    path.reverse();
    let joints = path.into_iter().map(|j| chain_joint(j, at)).collect::<Result<_, _>>().map_err(|m| ("urdf", m))?;
    Ok(Chain { joints })
}

fn child<'t>(node: roxmltree::Node<'t, 't>, tag: &str) -> Option<roxmltree::Node<'t, 't>> {
    node.children().find(|n| n.has_tag_name(tag))
}

fn chain_joint<'t>(j: &Joint<'t>, at: &dyn Fn(roxmltree::Node, &str, String) -> String) -> Result<ChainJoint, String> {
    let what = format!("joint \"{}\"", j.name);
    let err = |node: roxmltree::Node<'t, 't>, message: String| at(node, &what, message);
    let motion = match j.kind {
        "revolute" | "continuous" => Motion::Revolute,
        "prismatic" => Motion::Prismatic,
        "fixed" => Motion::Fixed,
        "floating" | "planar" => {
            return Err(err(
                j.node,
                format!(
                    "type `{}` is not supported in the arm's chain (revolute, continuous, prismatic and fixed are)",
                    j.kind
                ),
            ))
        }
        other => {
            return Err(err(
                j.node,
                format!(
                    "unknown joint type `{other}` (URDF has revolute, continuous, prismatic, fixed, floating, planar)"
                ),
            ))
        }
    };
    if let Some(mimic) = child(j.node, "mimic") {
        let of = mimic.attribute("joint").unwrap_or("?");
        return Err(err(mimic, format!("mimics joint \"{of}\": mimic joints are not supported in the arm's chain")));
    }
    let triple = |element: Option<roxmltree::Node<'t, 't>>,
                  attribute: &str,
                  default: [f64; 3]|
     -> Result<[f64; 3], String> {
        let Some(element) = element else { return Ok(default) };
        let Some(text) = element.attribute(attribute) else { return Ok(default) };
        let tag = element.tag_name().name();
        let values: Vec<f64> = text
            .split_whitespace()
            .map(|s| number(s).map_err(|m| err(element, format!("<{tag} {attribute}>: {m}"))))
            .collect::<Result<_, _>>()?;
        values.try_into().map_err(|_| err(element, format!("<{tag} {attribute}=\"{text}\">: expected three numbers")))
    };
    let origin = child(j.node, "origin");
    let (xyz, rpy) = (triple(origin, "xyz", [0.0; 3])?, triple(origin, "rpy", [0.0; 3])?);
    let axis_node = child(j.node, "axis");
    let mut axis = [1.0, 0.0, 0.0];
    if motion != Motion::Fixed {
        let a = triple(axis_node, "xyz", axis)?;
        // Scaled by the largest component before the norm, so that 0 0 1e200 neither
        // overflows nor 1e-200 underflows.
        let largest = a.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        if largest < MIN_AXIS {
            let written = axis_node.and_then(|n| n.attribute("xyz")).unwrap_or("1 0 0");
            return Err(err(
                axis_node.unwrap_or(j.node),
                format!("<axis xyz=\"{written}\">: no component reaches {MIN_AXIS:e}: a moving joint needs an axis"),
            ));
        }
        let scaled = a.map(|v| v / largest);
        let norm = scaled.iter().map(|v| v * v).sum::<f64>().sqrt();
        // Exactly the written axis when it is already a unit vector (0 0 1, 0 -1 0, …).
        axis = if norm == 1.0 { scaled } else { scaled.map(|v| v / norm) };
    }
    let (mut range, mut velocity) = (None, None);
    if let Some(limit) = child(j.node, "limit").filter(|_| motion != Motion::Fixed) {
        let value = |name: &str| -> Result<Option<f64>, String> {
            limit.attribute(name).map(|s| number(s).map_err(|m| err(limit, format!("<limit {name}>: {m}")))).transpose()
        };
        let (lower, upper) = (value("lower")?, value("upper")?);
        // The URDF spec's defaults are lower = upper = 0: a joint that cannot move. Rather
        // than lock it or drop the limits silently, nmm asks for the range.
        if j.kind != "continuous" {
            match (lower, upper) {
                (Some(lo), Some(hi)) if lo < hi => range = Some((lo, hi)),
                (Some(lo), Some(hi)) if lo > hi => {
                    return Err(err(limit, format!("<limit>: lower {lo} is above upper {hi}")));
                }
                (Some(lo), Some(_)) => {
                    return Err(err(
                        limit,
                        format!("<limit>: lower and upper are both {lo}: the joint could not move"),
                    ));
                }
                (lo, hi) => {
                    let missing = if lo.is_none() && hi.is_none() {
                        "lower and upper"
                    } else if lo.is_none() {
                        "lower"
                    } else {
                        "upper"
                    };
                    return Err(err(
                        limit,
                        format!(
                            "<limit>: no {missing} (the URDF default 0 would leave the {} joint no range): give both",
                            j.kind
                        ),
                    ));
                }
            }
        }
        velocity = value("velocity")?.filter(|&v| v > 0.0);
    }
    Ok(ChainJoint { name: j.name.to_string(), motion, xyz, rpy, axis, range, velocity })
}

/// Smallest largest component of a joint axis: below it the direction is refused.
pub const MIN_AXIS: f64 = 1e-9;

fn number(s: &str) -> Result<f64, String> {
    match s.parse::<f64>() {
        Ok(v) if v.is_finite() => Ok(v),
        Ok(v) => Err(format!("non-finite number `{v}`")),
        Err(_) => Err(format!("`{s}` is not a number")),
    }
}

/// A URDF name made into a model name: lower case, runs of other characters as one `_`, no
/// `_` at either end, and `j_` before a leading digit. Whether the result is allowed (not
/// reserved, not too long) the loader checks.
pub fn identifier(name: &str) -> String {
    let mut out = String::new();
    for ch in name.chars() {
        let ch = ch.to_ascii_lowercase();
        if ch.is_ascii_lowercase() || ch.is_ascii_digit() {
            out.push(ch);
        } else if !out.is_empty() && !out.ends_with('_') {
            out.push('_');
        }
    }
    while out.ends_with('_') {
        out.pop();
    }
    if out.is_empty() {
        out.push_str("joint");
    } else if out.starts_with(|c: char| c.is_ascii_digit()) {
        out.insert_str(0, "j_");
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    const TWO_LINKS: &str = r#"<robot name="r">
      <link name="a"/><link name="b"/><link name="c"/><link name="d"/>
      <joint name="j1" type="revolute"><parent link="a"/><child link="b"/>
        <origin xyz="0 0 1" rpy="0 0 1.5"/><axis xyz="0 0 2"/><limit lower="-1" upper="1" velocity="2"/></joint>
      <joint name="j2" type="prismatic"><parent link="b"/><child link="c"/><axis xyz="0 1 0"/></joint>
      <joint name="side" type="revolute"><parent link="a"/><child link="d"/></joint>
    </robot>"#;

    #[test]
    fn the_chain_between_two_links_skips_other_branches() {
        let c = chain("r.urdf", TWO_LINKS, "a", "c").unwrap();
        let names: Vec<&str> = c.joints.iter().map(|j| j.name.as_str()).collect();
        assert_eq!(names, ["j1", "j2"]);
        assert_eq!(c.joints[0].axis, [0.0, 0.0, 1.0]);
        assert_eq!(c.joints[0].xyz, [0.0, 0.0, 1.0]);
        assert_eq!(c.joints[0].range, Some((-1.0, 1.0)));
        assert_eq!(c.joints[1].motion, Motion::Prismatic);
        assert_eq!(chain("r.urdf", TWO_LINKS, "b", "c").unwrap().joints.len(), 1);
    }

    #[test]
    fn a_tip_on_another_branch_is_refused() {
        let (field, e) = chain("r.urdf", TWO_LINKS, "b", "d").unwrap_err();
        assert_eq!(field, "tip");
        assert!(e.contains("is not below the root link \"b\""), "{e}");
    }

    #[test]
    fn names_become_identifiers() {
        assert_eq!(identifier("panda_joint1"), "panda_joint1");
        assert_eq!(identifier("Shoulder-Pan Joint"), "shoulder_pan_joint");
        assert_eq!(identifier("base_link-base_fixed_joint"), "base_link_base_fixed_joint");
        assert_eq!(identifier("1st__joint_"), "j_1st_joint");
        assert_eq!(identifier("__"), "joint");
    }
}
