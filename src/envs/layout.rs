//! Observation layouts as tables: each row a joystick task writes (actor observation,
//! privileged observation, world-model state) is a list of named fields with sizes and, for the
//! normalized layouts, the raw bounds of their `[-1, 1]` map. The task kernel's offsets and
//! bounds (constants in its generated include), the CPU oracle (`RowWriter`) and the tables in
//! docs/tasks.md (`Layout::markdown`) are all made from these tables.

use super::variant::Variant;

/// How a field's raw value becomes the stored one.
#[derive(Clone, Debug, PartialEq)]
pub enum Scale {
    /// Stored as is.
    Raw,
    /// Multiplied by a constant (the low-dim actor's joint velocities: 0.1).
    Times(f64),
    /// `2 (x - lo) / (hi - lo) - 1`, one `[lo, hi]` per entry (or one for every entry).
    Bounds(Vec<[f64; 2]>),
    /// `2 (x - lo) / (hi - lo) - 1` over the joint's range padded by `pad` on both sides.
    JointRange { pad: f64 },
}

/// One named block of consecutive entries.
#[derive(Clone, Debug, PartialEq)]
pub struct Field {
    /// Upper-case key, the suffix of the kernel's constants (`OBS_GYRO`, `OBS_GYRO_LO`).
    pub key: &'static str,
    /// What it holds, for the documentation table.
    pub what: &'static str,
    pub len: usize,
    pub scale: Scale,
}

impl Field {
    fn new(key: &'static str, len: usize, what: &'static str) -> Self {
        Self { key, what, len, scale: Scale::Raw }
    }

    fn scaled(mut self, scale: Scale) -> Self {
        self.scale = scale;
        self
    }

    fn bounds(self, lo: f64, hi: f64) -> Self {
        self.scaled(Scale::Bounds(vec![[lo, hi]]))
    }

    /// The `[lo, hi]` of entry `i` of a `Bounds` field.
    pub fn entry_bounds(&self, i: usize) -> Option<[f64; 2]> {
        match &self.scale {
            Scale::Bounds(b) if b.len() == 1 => Some(b[0]),
            Scale::Bounds(b) => b.get(i).copied(),
            _ => None,
        }
    }
}

/// Which row of a task a layout describes.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Row {
    Actor,
    Privileged,
    WorldModel,
}

impl Row {
    /// Prefix of the kernel's constants for this row (offsets count from the row's start in
    /// the kernel's `[obs | privileged | wm]` record).
    pub fn prefix(self) -> &'static str {
        match self {
            Row::Actor => "OBS",
            Row::Privileged => "PRIV",
            Row::WorldModel => "WM",
        }
    }

    pub fn title(self) -> &'static str {
        match self {
            Row::Actor => "actor observation",
            Row::Privileged => "privileged observation",
            Row::WorldModel => "world-model state",
        }
    }
}

/// A row layout: fields in order, without gaps.
#[derive(Clone, Debug, PartialEq)]
pub struct Layout {
    pub row: Row,
    pub fields: Vec<Field>,
}

impl Layout {
    pub fn dim(&self) -> usize {
        self.fields.iter().map(|f| f.len).sum()
    }

    /// Offset of each field in order.
    pub fn offsets(&self) -> Vec<usize> {
        let mut at = 0;
        self.fields
            .iter()
            .map(|f| {
                let o = at;
                at += f.len;
                o
            })
            .collect()
    }

    /// The field with `key` and its offset.
    pub fn field(&self, key: &str) -> Option<(usize, &Field)> {
        self.offsets().into_iter().zip(&self.fields).find(|(_, f)| f.key == key)
    }

    /// `const {prefix}_{KEY}: u32` (offset from the start of the kernel's record, `base` being
    /// this row's start), plus `_LO`/`_HI` for fixed-bounds fields and `_SCALE`/`_PAD` for the
    /// others with a scale.
    pub fn wgsl_constants(&self, base: usize) -> String {
        let p = self.row.prefix();
        let mut out = format!("// {} ({} values)\n", self.row.title(), self.dim());
        for (o, f) in self.offsets().into_iter().zip(&self.fields) {
            out += &format!("const {p}_{}: u32 = {}u;\n", f.key, base + o);
            match &f.scale {
                Scale::Raw => {}
                Scale::Times(s) => out += &format!("const {p}_{}_SCALE: f32 = {};\n", f.key, wgsl_f32(*s)),
                Scale::JointRange { pad } => {
                    out += &format!("const {p}_{}_PAD: f32 = {};\n", f.key, wgsl_f32(*pad))
                }
                Scale::Bounds(b) => {
                    // One bound for every entry: a scalar; one per entry: a vector (at most 4).
                    assert!(b.len() == 1 || (b.len() == f.len && f.len <= 4), "{}: bounds", f.key);
                    for (side, i) in [("LO", 0), ("HI", 1)] {
                        let vals: Vec<String> = b.iter().map(|x| wgsl_f32(x[i])).collect();
                        let (ty, value) = if b.len() == 1 {
                            ("f32".to_string(), vals[0].clone())
                        } else {
                            (
                                format!("vec{}<f32>", b.len()),
                                format!("vec{}<f32>({})", b.len(), vals.join(", ")),
                            )
                        };
                        out += &format!("const {p}_{}_{side}: {ty} = {value};\n", f.key);
                    }
                }
            }
        }
        out
    }

    /// The documentation table: index range, key, content, scale.
    pub fn markdown(&self) -> String {
        let mut out = String::from("| index | key | content | stored as |\n|---|---|---|---|\n");
        for (o, f) in self.offsets().into_iter().zip(&self.fields) {
            let idx = if f.len == 1 { format!("{o}") } else { format!("{o}:{}", o + f.len) };
            let scale = match &f.scale {
                Scale::Raw => "raw".to_string(),
                Scale::Times(s) => format!("× {s}"),
                Scale::JointRange { pad } => format!("[q_lo − {pad}, q_hi + {pad}] → [−1, 1]"),
                Scale::Bounds(b) => {
                    let one = |[lo, hi]: [f64; 2]| format!("[{lo}, {hi}]");
                    let all: Vec<String> = b.iter().map(|x| one(*x)).collect();
                    format!("{} → [−1, 1]", all.join(" "))
                }
            };
            out += &format!("| {idx} | `{}` | {} | {scale} |\n", f.key, f.what);
        }
        out
    }
}

/// Shortest decimal that parses back to the same f64, written as a WGSL float literal.
fn wgsl_f32(x: f64) -> String {
    let s = format!("{x:?}");
    if s.contains('.') || s.contains('e') { s } else { format!("{s}.0") }
}

/// The three row layouts of a joystick task for a robot with `nu` actuated joints (the
/// world-model layout is empty where the task has none).
pub fn layouts(variant: Variant, nu: usize) -> [Layout; 3] {
    let n = nu;
    match variant {
        Variant::Joystick => {
            let actor = vec![
                Field::new("GRAVITY", 3, "gravity in the IMU frame (noise: gravity)"),
                Field::new("GYRO", 3, "gyro, IMU frame (noise: gyro)"),
                Field::new("COMMAND", 3, "command (v_x, v_y, ω_z)"),
                Field::new("PHASE", 2, "(cos φ_L, sin φ_L) · 1[‖c‖ > 0.01]"),
                Field::new("JOINT_POS", n, "q − q0 (noise: joint angle)"),
                Field::new("JOINT_VEL", n, "q̇ (noise: joint velocity, before the scale)")
                    .scaled(Scale::Times(0.1)),
                Field::new("LAST_ACTION", n, "previous action a_{t−1}"),
            ];
            let privileged = privileged_of(&actor, n);
            [
                Layout { row: Row::Actor, fields: actor },
                privileged,
                Layout { row: Row::WorldModel, fields: vec![] },
            ]
        }
        Variant::T1Joystick | Variant::G1Joystick => {
            let actor = vec![
                Field::new("BASE_VEL", 3, "IMU velocimeter, IMU frame (noise: linear velocity)"),
                Field::new("GYRO", 3, "gyro, IMU frame (noise: gyro)"),
                Field::new("GRAVITY", 3, "gravity in the IMU frame (noise: gravity)"),
                Field::new("COMMAND", 3, "command (v_x, v_y, ω_z)"),
                Field::new("JOINT_POS", n, "q − q0 (noise: joint angle)"),
                Field::new("JOINT_VEL", n, "q̇ (noise: joint velocity)"),
                Field::new("LAST_ACTION", n, "previous action a_{t−1}"),
                Field::new("PHASE", 4, "(cos φ_L, cos φ_R, sin φ_L, sin φ_R)"),
            ];
            let privileged = privileged_of(&actor, n);
            [
                Layout { row: Row::Actor, fields: actor },
                privileged,
                Layout { row: Row::WorldModel, fields: vec![] },
            ]
        }
        Variant::SimFinetune => {
            let actor = vec![
                Field::new("GRAVITY", 3, "gravity in the IMU frame (bounds [−1, 1]: stored raw)"),
                Field::new("GYRO", 3, "gyro, IMU frame").bounds(-1.5, 1.5),
                Field::new("JOINT_POS", n, "absolute joint angles q").scaled(Scale::JointRange { pad: 0.25 }),
                Field::new("JOINT_VEL", n, "q̇").bounds(-20.0, 20.0),
                Field::new("COMMAND", 3, "command (v_x, v_y, ω_z) (bounds [−1, 1]: stored raw)"),
                Field::new("CLOCK", 2, "(cos 2πp, sin 2πp) · 1[f > 1e-8] · 1[‖c‖ > 0.01] (stored raw)"),
                Field::new("ACTION", n, "the action just executed a_t (bounds [−1, 1]: stored raw)"),
            ];
            let tail = |vz_hi: f64| {
                vec![
                    Field::new("QUAT", 4, "base quaternion (w, x, y, z) (bounds [−1, 1]: stored raw)"),
                    Field::new("BASE_VEL", 3, "IMU velocimeter, IMU frame").scaled(Scale::Bounds(vec![
                        [-0.2, 2.5],
                        [-0.5, 0.5],
                        [-0.5, vz_hi],
                    ])),
                    Field::new("HEIGHT", 1, "base height (qpos z)").bounds(0.0, 0.8),
                ]
            };
            let mut privileged = prefixed(&actor);
            // The released code never sets the privileged v_z upper bound, so it stays 1.0.
            privileged.extend(tail(1.0));
            let mut wm = prefixed(&actor);
            wm.extend(tail(0.5));
            wm.push(Field::new("GAIT_PROCESS", 1, "gait process p").bounds(0.0, 1.0));
            wm.push(Field::new("GAIT_FREQUENCY", 1, "gait frequency f (f = 0 maps to −3)").bounds(1.0, 2.0));
            [
                Layout { row: Row::Actor, fields: actor },
                Layout { row: Row::Privileged, fields: privileged },
                Layout { row: Row::WorldModel, fields: wm },
            ]
        }
    }
}

/// The actor fields again, keys prefixed with `ACTOR_` (the noise-free copy that starts the
/// privileged and world-model rows).
fn prefixed(actor: &[Field]) -> Vec<Field> {
    actor
        .iter()
        .map(|f| Field {
            key: ACTOR_KEYS.iter().find(|(k, _)| *k == f.key).map(|(_, p)| *p).expect("actor key"),
            what: f.what,
            len: f.len,
            scale: f.scale.clone(),
        })
        .collect()
}

/// `ACTOR_` keys of every actor field (static strings for the prefixed copies).
const ACTOR_KEYS: [(&str, &str); 11] = [
    ("GRAVITY", "ACTOR_GRAVITY"),
    ("GYRO", "ACTOR_GYRO"),
    ("COMMAND", "ACTOR_COMMAND"),
    ("PHASE", "ACTOR_PHASE"),
    ("JOINT_POS", "ACTOR_JOINT_POS"),
    ("JOINT_VEL", "ACTOR_JOINT_VEL"),
    ("LAST_ACTION", "ACTOR_LAST_ACTION"),
    ("BASE_VEL", "ACTOR_BASE_VEL"),
    ("CLOCK", "ACTOR_CLOCK"),
    ("ACTION", "ACTOR_ACTION"),
    ("QUAT", "ACTOR_QUAT"),
];

/// The joystick privileged row: the actor row without noise, then the sensors and the state.
fn privileged_of(actor: &[Field], n: usize) -> Layout {
    let mut fields = prefixed(actor);
    for f in &mut fields {
        f.what = match f.key {
            "ACTOR_GRAVITY" => "actor gravity, noise-free",
            "ACTOR_GYRO" => "actor gyro, noise-free",
            "ACTOR_BASE_VEL" => "actor velocimeter, noise-free",
            "ACTOR_JOINT_POS" => "actor q − q0, noise-free",
            "ACTOR_JOINT_VEL" => "actor q̇, noise-free",
            _ => f.what,
        };
    }
    fields.extend([
        Field::new("GYRO", 3, "gyro, IMU frame"),
        Field::new("ACCEL", 3, "accelerometer, IMU frame (includes −g: +9.81 z at rest)"),
        Field::new("GRAVITY", 3, "gravity in the IMU frame"),
        Field::new("BASE_VEL", 3, "IMU velocimeter, IMU frame"),
        Field::new("WORLD_ANG_VEL", 3, "IMU angular velocity, world frame"),
        Field::new("JOINT_POS", n, "q − q0"),
        Field::new("JOINT_VEL", n, "q̇"),
        Field::new("HEIGHT", 1, "base height (qpos z)"),
        Field::new("TORQUE", n, "actuator forces"),
        Field::new("CONTACT", 2, "foot contacts (L, R)"),
        Field::new("FOOT_VEL_LEFT", 3, "left foot-site linear velocity, world frame"),
        Field::new("FOOT_VEL_RIGHT", 3, "right foot-site linear velocity, world frame"),
        Field::new("AIR_TIME", 2, "foot air times (L, R)"),
    ]);
    Layout { row: Row::Privileged, fields }
}

/// The documentation of a task's three layouts (docs/tasks.md holds one such block per
/// variant, between `<!-- layout:NAME -->` and `<!-- /layout -->`; a test keeps them equal).
pub fn markdown_for(variant: Variant, nu: usize) -> String {
    let mut out = String::new();
    for l in layouts(variant, nu).iter().filter(|l| !l.fields.is_empty()) {
        out += &format!("{} ({} values):\n\n{}\n", l.row.title(), l.dim(), l.markdown());
    }
    out
}

/// Writes one row through its layout: each field once, by key, raw values in; the field's scale
/// (times, bounds, padded joint range) is applied here. The CPU oracle builds its rows with it.
pub struct RowWriter<'a> {
    layout: &'a Layout,
    /// Joint ranges (action order), for `JointRange` fields.
    joint_ranges: &'a [(f64, f64)],
    values: Vec<f64>,
    written: Vec<bool>,
}

impl<'a> RowWriter<'a> {
    pub fn new(layout: &'a Layout, joint_ranges: &'a [(f64, f64)]) -> Self {
        let n = layout.dim();
        Self { layout, joint_ranges, values: vec![0.0; n], written: vec![false; layout.fields.len()] }
    }

    /// Store the raw `values` of field `key`. Panics on an unknown key, a wrong length or a
    /// second write (the oracle is test code: a mistake there must be loud).
    pub fn put(&mut self, key: &str, values: &[f64]) -> &mut Self {
        let i = self.layout.fields.iter().position(|f| f.key == key).unwrap_or_else(|| {
            panic!("{} layout has no field {key}", self.layout.row.title());
        });
        let f = &self.layout.fields[i];
        assert_eq!(values.len(), f.len, "{key}: {} values for a field of {}", values.len(), f.len);
        assert!(!self.written[i], "{key} written twice");
        self.written[i] = true;
        let at = self.layout.offsets()[i];
        for (e, &x) in values.iter().enumerate() {
            self.values[at + e] = match &f.scale {
                Scale::Raw => x,
                Scale::Times(s) => s * x,
                Scale::Bounds(_) => {
                    let [lo, hi] = f.entry_bounds(e).expect("bounds");
                    normalize(x, lo, hi)
                }
                Scale::JointRange { pad } => {
                    let (lo, hi) = self.joint_ranges[e];
                    normalize(x, lo - pad, hi + pad)
                }
            };
        }
        self
    }

    /// A row without fields (a task without a world-model state).
    pub fn is_empty(&self) -> bool {
        self.layout.fields.is_empty()
    }

    /// The row; panics if a field was not written.
    pub fn finish(&self) -> Vec<f64> {
        for (f, w) in self.layout.fields.iter().zip(&self.written) {
            assert!(*w, "{}: field {} not written", self.layout.row.title(), f.key);
        }
        self.values.clone()
    }
}

/// The layouts' `[-1, 1]` map: `2 (x - lo) / (hi - lo) - 1`.
pub fn normalize(x: f64, lo: f64, hi: f64) -> f64 {
    2.0 * (x - lo) / (hi - lo) - 1.0
}

/// Inverse of `normalize`.
pub fn denormalize(y: f64, lo: f64, hi: f64) -> f64 {
    lo + (y + 1.0) * 0.5 * (hi - lo)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn dims_are_the_published_sizes() {
        let dims = |v, nu| layouts(v, nu).map(|l| l.dim());
        assert_eq!(dims(Variant::Joystick, 12), [47, 109, 0]);
        assert_eq!(dims(Variant::SimFinetune, 12), [47, 55, 57]);
        assert_eq!(dims(Variant::T1Joystick, 23), [85, 180, 0]);
        assert_eq!(dims(Variant::G1Joystick, 29), [103, 216, 0]);
    }

    #[test]
    fn privileged_and_wm_rows_start_with_the_actor_row() {
        for (v, nu) in [(Variant::Joystick, 12), (Variant::SimFinetune, 12), (Variant::G1Joystick, 29)] {
            let [a, p, w] = layouts(v, nu);
            for other in [&p, &w].into_iter().filter(|l| !l.fields.is_empty()) {
                for (o, f) in a.offsets().into_iter().zip(&a.fields) {
                    let (po, pf) = other.field(&format!("ACTOR_{}", f.key)).expect("prefixed field");
                    assert_eq!((po, pf.len, &pf.scale), (o, f.len, &f.scale), "{v:?} {}", f.key);
                }
            }
        }
    }

    #[test]
    fn writer_applies_scales_and_checks_completeness() {
        let [a, ..] = layouts(Variant::SimFinetune, 12);
        let ranges = vec![(-1.0, 1.0); 12];
        let mut w = RowWriter::new(&a, &ranges);
        w.put("GRAVITY", &[0.0, 0.0, -1.0]).put("GYRO", &[1.5, 0.0, -0.75]);
        w.put("JOINT_POS", &[1.25; 12]).put("JOINT_VEL", &[10.0; 12]).put("COMMAND", &[0.5, 0.0, 0.0]);
        w.put("CLOCK", &[1.0, 0.0]).put("ACTION", &[0.0; 12]);
        let row = w.finish();
        assert_eq!(&row[3..6], &[1.0, 0.0, -0.5]);
        assert_eq!(row[6], 1.0, "q at the padded upper bound");
        assert_eq!(row[18], 0.5);
        let caught = std::panic::catch_unwind(|| RowWriter::new(&a, &ranges).finish());
        assert!(caught.is_err(), "an unwritten field must be an error");
        assert_eq!(denormalize(normalize(0.3, -0.2, 2.5), -0.2, 2.5), 0.3);
    }

    #[test]
    fn wgsl_constants_name_offsets_and_bounds() {
        let [_, p, _] = layouts(Variant::SimFinetune, 12);
        let text = p.wgsl_constants(47);
        assert!(text.contains("const PRIV_QUAT: u32 = 94u;"), "{text}");
        assert!(text.contains("const PRIV_BASE_VEL_HI: vec3<f32> = vec3<f32>(2.5, 0.5, 1.0);"), "{text}");
        assert!(text.contains("const PRIV_HEIGHT_LO: f32 = 0.0;"), "{text}");
        assert!(text.contains("const PRIV_ACTOR_JOINT_POS_PAD: f32 = 0.25;"), "{text}");
    }
}
