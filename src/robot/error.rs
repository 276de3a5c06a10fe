//! Errors of robot loading: each names the file and the element at fault.

/// A problem with a robot description (URDF or sidecar TOML).
#[derive(Debug, thiserror::Error)]
pub enum ModelError {
    #[error("{file}: cannot read: {source}")]
    Io { file: String, source: std::io::Error },
    #[error("{file}: not a valid URDF: {what}")]
    Urdf { file: String, what: String },
    #[error("{file}: not a valid sidecar TOML: {what}")]
    Toml { file: String, what: String },
    #[error("{file}: joint `{joint}` names unknown {role} link `{link}`")]
    UnknownLink { file: String, joint: String, role: &'static str, link: String },
    #[error("{file}: link `{link}` is declared twice")]
    DuplicateLink { file: String, link: String },
    #[error("{file}: joint `{joint}` is declared twice")]
    DuplicateJoint { file: String, joint: String },
    #[error("{file}: link `{link}` is the child of two joints (`{first}` and `{second}`)")]
    TwoParents { file: String, link: String, first: String, second: String },
    #[error("{file}: the joints form a cycle through links {links}")]
    Cycle { file: String, links: String },
    #[error("{file}: {count} root links ({links}); a robot must be one tree")]
    RootCount { file: String, count: usize, links: String },
    #[error("{file}: joint `{joint}` has a zero axis")]
    ZeroAxis { file: String, joint: String },
    #[error(
        "{file}: joint `{joint}` has unsupported type `{kind}` (supported: revolute, continuous, prismatic, fixed)"
    )]
    UnsupportedJoint { file: String, joint: String, kind: String },
    #[error("{file}: joint `{joint}` has invalid limits lower {lower} > upper {upper}")]
    BadLimits { file: String, joint: String, lower: f64, upper: f64 },
    #[error("{file}: link `{link}` has an invalid inertial: {what}")]
    BadInertia { file: String, link: String, what: String },
    #[error("{file}: joint `{joint}` moves no mass (its whole subtree is massless), so M would be singular")]
    MasslessSubtree { file: String, joint: String },
    #[error("{file}: {field} names joint `{joint}`, which does not exist in {urdf}")]
    UnknownJoint { file: String, field: String, joint: String, urdf: String },
    #[error("{file}: {field} names link `{link}`, which does not exist in {urdf}")]
    UnknownSidecarLink { file: String, field: String, link: String, urdf: String },
    #[error("{file}: {field}: {what}")]
    Sidecar { file: String, field: String, what: String },
    #[error("unknown robot `{0}` (built in: {1}); or give a path to a sidecar .toml")]
    UnknownRobot(String, String),
}
