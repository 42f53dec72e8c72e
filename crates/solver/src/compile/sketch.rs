//! A sketch compiled to its loop system, in stages (the methods of [`Compiler`], in the order they
//! run): the counts and ids, the joints and the sketch's size, the links, the drivers (which decide
//! each driven link's centre and reference edge), the ground, the blocks of prismatic pairs, the
//! moving links, the blocks' vectors, the sliders, then the open chains closed and the loops found.
//!
//! Each rigid link becomes a star of vectors from one of its joints (its centre) to the others; all
//! share the link's angle variable φ, the first with offset 0 and the k-th with the constant angle
//! it makes with the first in the sketch, so a plate keeps its shape. The ground becomes a star of
//! fixed vectors. A slider becomes a vector of variable length from a point of its carrier to the
//! sliding joint, along the carrier's line. An extensible link is one vector whose length and angle
//! are both variables.

use std::collections::{BTreeMap, BTreeSet, HashMap, HashSet};

use glam::DVec2;

use super::graph::find_loops;
use crate::error::ModelError;
use crate::format::{
    DriverKind, DriverSpec, MIN_RELATIVE_LENGTH, Sketch, SketchSlider, check_count, check_ids, check_number,
    driver_numbers,
};
use crate::system::{Angle, Driver, DriverTarget, Joint, Length, LoopSystem, Role, Var, VarKind, Vector};

/// The name of the frame as a carrier (`"on": "ground"`).
const GROUND: &str = "ground";

/// Makes the names nbar gives vectors (`ground:J`, `LINK:J`) unique against every id of the sketch
/// and each other: a vector named after its own link or slider keeps the name; a made-up name that
/// an id of the user's (or an earlier vector) already has gets `~2`, `~3`, … (a link the user named
/// `ground:O4` keeps that name, and the ground's vector to O4 becomes `ground:O4~2`).
fn unique_vector_names(vectors: &mut [Vector], sketch: &Sketch) {
    let mut taken: BTreeSet<String> = (sketch.links.iter().map(|l| l.id.clone()))
        .chain(sketch.sliders.iter().map(|s| s.id.clone()))
        .collect();
    for v in vectors.iter_mut() {
        let owned = match &v.role {
            Role::Link { link } | Role::Extensible { link } => *link == v.name,
            Role::Slider { slider, .. } => *slider == v.name,
            Role::Ground | Role::Virtual { .. } => false,
        };
        if owned {
            continue;
        }
        if taken.contains(&v.name) {
            let base = v.name.clone();
            let mut k = 2;
            while taken.contains(&format!("{base}~{k}")) {
                k += 1;
            }
            v.name = format!("{base}~{k}");
        }
        taken.insert(v.name.clone());
    }
}

/// The body a vector is carried by, while compiling.
#[derive(Clone)]
struct Body {
    /// Its angle: fixed (ground) or a variable, and the sketch angle of its reference edge.
    angle: Option<usize>,
    seed_angle: f64,
    joints: Vec<usize>,
}

/// An angle driver's link, as the drivers stage found it: the driver, and the joints its angle is
/// measured about and toward (the link's centre and reference edge).
#[derive(Clone, Copy)]
struct AngleDriven {
    driver: usize,
    about: usize,
    toward: usize,
}

impl Sketch {
    /// Compiles the sketch into a loop system, applying the paper's default drivers when it has none.
    ///
    /// # Errors
    /// When an id is repeated or unknown, a value is out of range, or the links do not make loops (the error names the item).
    pub fn compile(&self) -> Result<LoopSystem, ModelError> {
        if !self.drivers.is_empty() {
            return self.compile_as_is();
        }
        self.with_default_drivers()?.compile_as_is()
    }

    /// Compiles the sketch with exactly the drivers it lists.
    pub(crate) fn compile_as_is(&self) -> Result<LoopSystem, ModelError> {
        if let Some(sketch) = self.with_points()? {
            return sketch.compile_as_is();
        }
        if let Some(f) = &self.form
            && f != "sketch"
        {
            return Err(ModelError::UnknownForm(f.clone()));
        }
        self.check_counts_and_ids()?;
        let mut c = Compiler::new(self)?;
        c.links()?;
        c.drivers()?;
        c.ground()?;
        c.find_blocks()?;
        c.moving_links()?;
        c.blocks()?;
        for s in &self.sliders {
            c.slider(s)?;
        }
        c.finish()
    }

    /// The stage before anything is built: every list within its limit (a link over k joints makes
    /// k − 1 vectors, counted first, so that 100 plates over the same 1 000 joints are refused at
    /// once) and the ids of joints, links and sliders non-empty and unique.
    fn check_counts_and_ids(&self) -> Result<(), ModelError> {
        check_count("joints", self.joints.len())?;
        check_count("links", self.links.len())?;
        check_count(
            "vectors the links make (one per joint a link lists beyond its first)",
            self.links
                .iter()
                .map(|l| l.joints.len().saturating_sub(1).max(1))
                .sum(),
        )?;
        check_count("sliders", self.sliders.len())?;
        check_count("drivers", self.drivers.len())?;
        check_ids(
            "joint",
            self.joints
                .iter()
                .enumerate()
                .map(|(k, j)| ("joints", k, j.id.as_str())),
        )?;
        check_ids(
            "link or slider",
            (self.links.iter().enumerate())
                .map(|(k, l)| ("links", k, l.id.as_str()))
                .chain((self.sliders.iter().enumerate()).map(|(k, s)| ("sliders", k, s.id.as_str()))),
        )
    }
}

/// One sketch's compilation in progress: the lookups of its ids, the joints as checked, and the
/// system as built so far. Its methods are the stages, run in order by [`Sketch::compile_as_is`].
struct Compiler<'a> {
    sketch: &'a Sketch,
    link_index: HashMap<&'a str, usize>,
    slider_ids: HashSet<&'a str>,
    joint_of: BTreeMap<&'a str, usize>,
    joints: Vec<Joint>,
    /// The span of the sketch, and the shortest edge between two of its joints that do not coincide.
    size: f64,
    min_len: f64,
    /// Each link's joints, and whether it is part of the ground.
    link_joints: Vec<Vec<usize>>,
    ground_link: Vec<bool>,
    grounds: Vec<usize>,
    system: LoopSystem,
    angle_driver_of: BTreeMap<usize, AngleDriven>,
    /// A slider's or extensible link's id → its length driver.
    length_driver_of: BTreeMap<String, usize>,
    /// (driver, end joint) of each driver of a free end.
    end_drivers: Vec<(usize, usize)>,
    drivers: Vec<Option<Driver>>,
    bodies: BTreeMap<String, Body>,
    block_of: BTreeMap<&'a str, &'a SketchSlider>,
}

impl<'a> Compiler<'a> {
    /// The lookups of the sketch's ids, its joints with their coordinates checked, and its size.
    fn new(sketch: &'a Sketch) -> Result<Compiler<'a>, ModelError> {
        let mut joints = Vec::with_capacity(sketch.joints.len());
        for j in &sketch.joints {
            let item = format!("joint `{}`", j.id);
            let p = DVec2::new(check_number(&item, "x", j.x)?, check_number(&item, "y", j.y)?);
            joints.push(Joint {
                name: j.id.clone(),
                ground: j.ground,
                seed: p,
            });
        }
        let (lo, hi) = joints.iter().fold(
            (DVec2::splat(f64::INFINITY), DVec2::splat(f64::NEG_INFINITY)),
            |(lo, hi), j| (lo.min(j.seed), hi.max(j.seed)),
        );
        let size = if joints.is_empty() {
            0.0
        } else {
            (hi - lo).max_element()
        };
        Ok(Compiler {
            sketch,
            link_index: (sketch.links.iter().enumerate())
                .map(|(k, l)| (l.id.as_str(), k))
                .collect(),
            slider_ids: sketch.sliders.iter().map(|x| x.id.as_str()).collect(),
            joint_of: (sketch.joints.iter().enumerate())
                .map(|(k, j)| (j.id.as_str(), k))
                .collect(),
            joints,
            size,
            min_len: 0.0,
            link_joints: Vec::with_capacity(sketch.links.len()),
            ground_link: Vec::new(),
            grounds: Vec::new(),
            system: LoopSystem {
                name: sketch.name.clone(),
                joints: Vec::new(),
                vectors: Vec::new(),
                angles: Vec::new(),
                lengths: Vec::new(),
                loops: Vec::new(),
                drivers: Vec::new(),
                placement: Vec::new(),
            },
            angle_driver_of: BTreeMap::new(),
            length_driver_of: BTreeMap::new(),
            end_drivers: Vec::new(),
            drivers: vec![None; sketch.drivers.len()],
            bodies: BTreeMap::new(),
            block_of: BTreeMap::new(),
        })
    }

    fn find_joint(&self, id: &str, referrer: String) -> Result<usize, ModelError> {
        self.joint_of.get(id).copied().ok_or(ModelError::UnknownId {
            kind: "joint",
            id: id.into(),
            referrer,
        })
    }

    /// The length and angle of the edge from joint `a` to joint `b` as sketched; an error naming
    /// `item` when they coincide.
    fn edge(&self, a: usize, b: usize, item: &str) -> Result<(f64, f64), ModelError> {
        let d = self.joints[b].seed - self.joints[a].seed;
        let r = d.length();
        if !(r > self.min_len) {
            return Err(ModelError::BadLength {
                item: format!(
                    "{item}: joints `{}` and `{}` coincide",
                    self.joints[a].name, self.joints[b].name
                ),
                value: r,
            });
        }
        Ok((r, d.y.atan2(d.x)))
    }

    /// The links' joints checked (known, distinct, at least two; ground links mark their joints
    /// ground); which links are part of the ground; the ground joints (there must be one).
    fn links(&mut self) -> Result<(), ModelError> {
        for l in &self.sketch.links {
            let mut js = Vec::new();
            for id in &l.joints {
                let k = self.find_joint(id, format!("link `{}`", l.id))?;
                if js.contains(&k) {
                    return Err(ModelError::LinkJoints {
                        link: l.id.clone(),
                        count: l.joints.len() - 1,
                    });
                }
                js.push(k);
            }
            if js.len() < 2 {
                return Err(ModelError::LinkJoints {
                    link: l.id.clone(),
                    count: js.len(),
                });
            }
            if l.ground {
                if l.extensible {
                    return Err(ModelError::BadValue {
                        item: format!("link `{}`", l.id),
                        field: "extensible",
                        message: "a ground link cannot change length".into(),
                    });
                }
                for &k in &js {
                    self.joints[k].ground = true;
                }
            } else if l.id == GROUND {
                return Err(ModelError::BadValue {
                    item: "link `ground`".into(),
                    field: "id",
                    message: "the id `ground` is reserved for the frame; mark the link `\"ground\": true` or rename it".into(),
                });
            } else if l.extensible && js.len() != 2 {
                return Err(ModelError::BadValue {
                    item: format!("link `{}`", l.id),
                    field: "extensible",
                    message: format!("only a binary link can change length; it has {} joints", js.len()),
                });
            }
            self.link_joints.push(js);
        }
        // A link whose joints are all ground joints is part of the ground (the paper draws the frame
        // as link 1, and so do users): it is neither a moving link nor a candidate for a driver.
        let joints = &self.joints;
        self.ground_link = (self.sketch.links.iter())
            .zip(&self.link_joints)
            .map(|(l, js)| l.ground || (!l.extensible && js.iter().all(|&k| joints[k].ground)))
            .collect();
        self.grounds = (0..joints.len()).filter(|&k| joints[k].ground).collect();
        if self.grounds.is_empty() {
            return Err(ModelError::NoGround);
        }
        self.min_len = (self.size * MIN_RELATIVE_LENGTH).max(f64::MIN_POSITIVE * 1e10);
        self.system.joints = self.joints.clone();
        Ok(())
    }

    /// What each driver drives: an end, a link's angle (its centre and reference edge), or a
    /// slider's or extensible link's length; each checked against its kind.
    fn drivers(&mut self) -> Result<(), ModelError> {
        for (d, spec) in self.sketch.drivers.iter().enumerate() {
            let label = spec.label(d);
            let bad = |message: &str| ModelError::BadDriver {
                driver: label.clone(),
                message: message.into(),
            };
            if spec.vector.is_some() {
                return Err(bad(
                    "`vector` belongs to the loop form; in a sketch name a `link` or `slider`",
                ));
            }
            super::open::check_path_fields(spec, &label)?;
            if let Some(end) = &spec.end {
                if spec.link.is_some() || spec.slider.is_some() {
                    return Err(bad(
                        "a driver of an end names only the `end`, not a `link` or `slider`",
                    ));
                }
                if spec.about.is_some() || spec.toward.is_some() {
                    return Err(bad("`about` and `toward` belong to a link's angle driver"));
                }
                let joint = self.find_joint(end, format!("driver `{label}`"))?;
                if self.joints[joint].ground {
                    return Err(bad(&format!(
                        "`{end}` is a ground joint: it cannot be a free end"
                    )));
                }
                self.end_drivers.push((d, joint));
                continue;
            }
            match spec.kind {
                DriverKind::Angle => self.angle_driver(d, spec, &label)?,
                DriverKind::Line | DriverKind::Circle | DriverKind::Points => {
                    return Err(bad("a line or circle driver moves a free end: name its `end`"));
                }
                DriverKind::Length => self.length_driver(d, spec, &label)?,
            }
        }
        Ok(())
    }

    /// An angle driver: its link (a moving one), and the joints its angle is measured about and
    /// toward (by default the link's first joint and the next).
    fn angle_driver(&mut self, d: usize, spec: &DriverSpec, label: &str) -> Result<(), ModelError> {
        let bad = |message: String| ModelError::BadDriver {
            driver: label.into(),
            message,
        };
        let Some(link_id) = &spec.link else {
            return Err(bad("an angle driver needs a `link`".into()));
        };
        let Some(&li) = self.link_index.get(link_id.as_str()) else {
            return Err(ModelError::UnknownId {
                kind: "link",
                id: link_id.clone(),
                referrer: format!("driver `{label}`"),
            });
        };
        if self.sketch.links[li].ground {
            return Err(bad(format!(
                "link `{link_id}` is the ground and cannot be driven"
            )));
        }
        if self.ground_link[li] {
            return Err(bad(format!(
                "link `{link_id}` joins only ground joints, so it is part of the ground and cannot be driven"
            )));
        }
        let js = &self.link_joints[li];
        let joint_on_link = |id: &Option<String>, field: &str| -> Result<Option<usize>, ModelError> {
            match id {
                None => Ok(None),
                Some(id) => {
                    let k = self.find_joint(id, format!("driver `{label}`"))?;
                    if js.contains(&k) {
                        Ok(Some(k))
                    } else {
                        Err(bad(format!(
                            "{field} joint `{id}` is not a joint of link `{link_id}`"
                        )))
                    }
                }
            }
        };
        let about = joint_on_link(&spec.about, "about")?.unwrap_or(js[0]);
        let toward = joint_on_link(&spec.toward, "toward")?
            .unwrap_or_else(|| js.iter().copied().find(|&k| k != about).unwrap_or(about));
        if toward == about {
            return Err(bad("`about` and `toward` must be different joints".into()));
        }
        let driven = AngleDriven {
            driver: d,
            about,
            toward,
        };
        if self.angle_driver_of.insert(li, driven).is_some() {
            return Err(bad(format!("link `{link_id}` has two angle drivers")));
        }
        if spec.slider.is_some() {
            return Err(bad("an angle driver drives a `link`, not a `slider`".into()));
        }
        Ok(())
    }

    /// A length driver: exactly one of a slider or an extensible link, driven once.
    fn length_driver(&mut self, d: usize, spec: &DriverSpec, label: &str) -> Result<(), ModelError> {
        let bad = |message: String| ModelError::BadDriver {
            driver: label.into(),
            message,
        };
        let unknown = |kind: &'static str, id: &str| ModelError::UnknownId {
            kind,
            id: id.into(),
            referrer: format!("driver `{label}`"),
        };
        let target = match (&spec.slider, &spec.link) {
            (Some(s), None) => {
                if !self.slider_ids.contains(s.as_str()) {
                    return Err(unknown("slider", s));
                }
                s.clone()
            }
            (None, Some(l)) => match self.link_index.get(l.as_str()).map(|&k| &self.sketch.links[k]) {
                None => return Err(unknown("link", l)),
                Some(x) if !x.extensible => {
                    return Err(bad(format!(
                        "link `{l}` has a fixed length; mark it `\"extensible\": true` to drive its length"
                    )));
                }
                Some(_) => l.clone(),
            },
            _ => {
                return Err(bad(
                    "a length driver needs exactly one of `slider` or `link`".into()
                ));
            }
        };
        if self.length_driver_of.insert(target.clone(), d).is_some() {
            return Err(bad(format!("`{target}` has two length drivers")));
        }
        Ok(())
    }

    /// The ground: a star of fixed vectors from the first ground joint, and the frame as a body.
    fn ground(&mut self) -> Result<(), ModelError> {
        let g0 = self.grounds[0];
        for &g in &self.grounds[1..] {
            let (r, theta) = self.edge(g0, g, "ground")?;
            self.system.vectors.push(Vector {
                name: format!("ground:{}", self.joints[g].name),
                from: Some(g0),
                to: Some(g),
                r: Length::Fixed(r),
                theta: Angle::Fixed(theta),
                role: Role::Ground,
                seed_r: r,
                seed_theta: theta,
            });
        }
        self.bodies.insert(
            GROUND.into(),
            Body {
                angle: None,
                seed_angle: 0.0,
                joints: self.grounds.clone(),
            },
        );
        Ok(())
    }

    /// The blocks of prismatic pairs: links that take their carrier's angle, each checked (a moving
    /// rigid link, not its own carrier, holding the slider's joint, undriven, of one slider).
    fn find_blocks(&mut self) -> Result<(), ModelError> {
        for sl in &self.sketch.sliders {
            let Some(b) = &sl.block else { continue };
            let bad = |message: String| ModelError::BadSlider {
                slider: sl.id.clone(),
                message,
            };
            let Some(&li) = self.link_index.get(b.as_str()) else {
                return Err(ModelError::UnknownId {
                    kind: "link",
                    id: b.clone(),
                    referrer: format!("slider `{}` (its block)", sl.id),
                });
            };
            let sketch = self.sketch;
            let l = &sketch.links[li];
            if l.ground || self.ground_link[li] || l.extensible {
                return Err(bad(format!(
                    "its block `{b}` must be a moving rigid link (it is {})",
                    if l.extensible {
                        "extensible"
                    } else {
                        "part of the ground"
                    }
                )));
            }
            if *b == sl.on {
                return Err(bad(format!("its block `{b}` is its carrier")));
            }
            if !l.joints.contains(&sl.joint) {
                return Err(bad(format!(
                    "its joint `{}` is not a joint of its block `{b}`: the block slides on it",
                    sl.joint
                )));
            }
            if self.angle_driver_of.contains_key(&li) {
                return Err(bad(format!(
                    "its block `{b}` has an angle driver, but a block keeps its carrier's angle"
                )));
            }
            if self.block_of.insert(b.as_str(), sl).is_some() {
                return Err(bad(format!("link `{b}` is the block of two sliders")));
            }
        }
        Ok(())
    }

    /// Gives driver `d` its variable `target`, its numbers checked and its initial value `seed`
    /// unless the file gives one.
    fn drive(&mut self, d: usize, target: DriverTarget, seed: f64) -> Result<(), ModelError> {
        let spec = &self.sketch.drivers[d];
        let (value, rate, accel) = driver_numbers(spec, &spec.label(d), seed)?;
        self.drivers[d] = Some(Driver {
            name: spec.label(d),
            target,
            value,
            rate,
            accel,
            path: None,
        });
        Ok(())
    }

    /// The moving links, in file order (a link between ground pivots carries sliders as the ground
    /// does; blocks wait for their carriers).
    fn moving_links(&mut self) -> Result<(), ModelError> {
        for (li, l) in self.sketch.links.iter().enumerate() {
            if l.ground {
                continue;
            }
            if self.ground_link[li] {
                if let Some(g) = self.bodies.get(GROUND).cloned() {
                    self.bodies.insert(l.id.clone(), g);
                }
                continue;
            }
            if self.block_of.contains_key(l.id.as_str()) {
                continue;
            }
            self.moving_link(li)?;
        }
        Ok(())
    }

    /// A moving link: its angle variable (driven or unknown) from its centre along its reference
    /// edge, then its vectors (one of variable length when extensible, else a star to its joints).
    fn moving_link(&mut self, li: usize) -> Result<(), ModelError> {
        let sketch = self.sketch;
        let l = &sketch.links[li];
        let js = self.link_joints[li].clone();
        let item = format!("link `{}`", l.id);
        let driven = self.angle_driver_of.get(&li).copied();
        let (centre, first) = driven.map_or((js[0], js[1]), |a| (a.about, a.toward));
        let (r0, th0) = self.edge(centre, first, &item)?;
        let var = self.system.angles.len();
        let kind = driven.map_or(VarKind::Unknown, |a| VarKind::Driven(a.driver));
        self.system.angles.push(Var {
            name: format!("θ({})", l.id),
            kind,
            root: self.system.vectors.len(),
            seed: th0,
            nonnegative: false,
        });
        if let VarKind::Driven(d) = kind {
            self.drive(d, DriverTarget::Angle(var), th0)?;
        }
        let theta = Angle::Var { var, offset: 0.0 };
        if l.extensible {
            let lv = self.length_var(&l.id, r0, true)?;
            self.push(
                l.id.clone(),
                centre,
                first,
                Length::Var(lv),
                theta,
                Role::Extensible { link: l.id.clone() },
                th0,
            );
        } else {
            let role = Role::Link { link: l.id.clone() };
            self.push(
                l.id.clone(),
                centre,
                first,
                Length::Fixed(r0),
                theta,
                role.clone(),
                th0,
            );
            for &k in &js {
                if k == centre || k == first {
                    continue;
                }
                let (r, th) = self.edge(centre, k, &item)?;
                let name = format!("{}:{}", l.id, self.joints[k].name);
                let theta = Angle::Var {
                    var,
                    offset: th - th0,
                };
                self.push(name, centre, k, Length::Fixed(r), theta, role.clone(), th);
            }
        }
        let body = Body {
            angle: Some(var),
            seed_angle: th0,
            joints: js,
        };
        self.bodies.insert(l.id.clone(), body);
        Ok(())
    }

    /// A new length variable of the link or slider `id` (driven when a driver names it), seeded at
    /// `seed`, its root the next vector.
    fn length_var(&mut self, id: &str, seed: f64, nonnegative: bool) -> Result<usize, ModelError> {
        let lv = self.system.lengths.len();
        let kind = self
            .length_driver_of
            .get(id)
            .map_or(VarKind::Unknown, |&d| VarKind::Driven(d));
        self.system.lengths.push(Var {
            name: format!("r({id})"),
            kind,
            root: self.system.vectors.len(),
            seed,
            nonnegative,
        });
        if let VarKind::Driven(d) = kind {
            self.drive(d, DriverTarget::Length(lv), seed)?;
        }
        Ok(lv)
    }

    /// Adds a vector from joint `from` to joint `to`, seeded at its sketched length (its length
    /// variable's seed when it has one) and angle `seed_theta`.
    #[allow(clippy::too_many_arguments)]
    fn push(
        &mut self,
        name: String,
        from: usize,
        to: usize,
        r: Length,
        theta: Angle,
        role: Role,
        seed_theta: f64,
    ) {
        let seed_r = match r {
            Length::Fixed(r) => r,
            Length::Var(lv) => self.system.lengths[lv].seed,
        };
        self.system.vectors.push(Vector {
            name,
            from: Some(from),
            to: Some(to),
            r,
            theta,
            role,
            seed_r,
            seed_theta,
        });
    }

    /// The blocks' vectors: each at its carrier's angle plus its sketched offset (fixed on the
    /// ground), in an order where every carrier comes first; an error when blocks carry each other
    /// in a ring or a carrier is not a link.
    fn blocks(&mut self) -> Result<(), ModelError> {
        let sketch = self.sketch;
        let mut pending: Vec<(usize, &SketchSlider)> = (sketch.links.iter().enumerate())
            .filter_map(|(li, l)| self.block_of.get(l.id.as_str()).map(|&sl| (li, sl)))
            .collect();
        while !pending.is_empty() {
            let before = pending.len();
            let mut k = 0;
            while k < pending.len() {
                let (li, sl) = pending[k];
                let Some(carrier) = self.bodies.get(&sl.on).cloned() else {
                    k += 1;
                    continue;
                };
                self.block(li, carrier)?;
                pending.remove(k);
            }
            if pending.len() == before {
                let (_, sl) = pending[0];
                return Err(ModelError::BadSlider {
                    slider: sl.id.clone(),
                    message: format!(
                        "its carrier `{}` is not a link of the sketch, or its blocks carry each other in a ring",
                        sl.on
                    ),
                });
            }
        }
        Ok(())
    }

    /// One block's vectors, from its first joint, at the angle of its `carrier`; sliders on the
    /// block then run along lines at that angle.
    fn block(&mut self, li: usize, carrier: Body) -> Result<(), ModelError> {
        let sketch = self.sketch;
        let l = &sketch.links[li];
        let js = self.link_joints[li].clone();
        let item = format!("link `{}`", l.id);
        for &j in &js[1..] {
            let (r, th) = self.edge(js[0], j, &item)?;
            let theta = match carrier.angle {
                None => Angle::Fixed(th),
                Some(var) => Angle::Var {
                    var,
                    offset: th - carrier.seed_angle,
                },
            };
            let name = if j == js[1] {
                l.id.clone()
            } else {
                format!("{}:{}", l.id, self.joints[j].name)
            };
            self.push(
                name,
                js[0],
                j,
                Length::Fixed(r),
                theta,
                Role::Link { link: l.id.clone() },
                th,
            );
        }
        let body = Body {
            angle: carrier.angle,
            seed_angle: carrier.seed_angle,
            joints: js,
        };
        self.bodies.insert(l.id.clone(), body);
        Ok(())
    }

    /// A slider: a vector of variable length (its travel) from its line's point to its joint, at
    /// its line's angle on its carrier.
    fn slider(&mut self, s: &SketchSlider) -> Result<(), ModelError> {
        let bad = |message: String| ModelError::BadSlider {
            slider: s.id.clone(),
            message,
        };
        let Some(body) = self.bodies.get(&s.on).cloned() else {
            if self.sketch.links.iter().any(|l| l.id == s.on && l.ground) {
                return Err(bad(format!(
                    "link `{}` is part of the ground: use `\"on\": \"ground\"`",
                    s.on
                )));
            }
            return Err(ModelError::UnknownId {
                kind: "link",
                id: s.on.clone(),
                referrer: format!("slider `{}`", s.id),
            });
        };
        let joint = self.find_joint(&s.joint, format!("slider `{}`", s.id))?;
        // Points given by coordinates were made joints of their carriers by `with_points`.
        let through_id = s.through.joint().unwrap_or_default();
        let through = self.find_joint(through_id, format!("slider `{}`", s.id))?;
        if body.joints.contains(&joint) {
            return Err(bad(format!(
                "its joint `{}` is on its own carrier `{}`: a joint cannot slide along the link it belongs to",
                s.joint, s.on
            )));
        }
        if !body.joints.contains(&through) {
            return Err(bad(format!(
                "line point `{}` is not a joint of `{}` (give a joint of it, or the point's coordinates [x, y])",
                s.through, s.on
            )));
        }
        let dir = self.slider_direction(s, &body, through)?;
        let u = crate::complex::unit(dir);
        let d = self.joints[joint].seed - self.joints[through].seed;
        let travel = d.dot(u);
        let off = crate::complex::cross(u, d);
        if off.abs() > 1e-6 * self.size.max(f64::MIN_POSITIVE) {
            return Err(bad(format!(
                "joint `{}` lies {off:.3e} off its line; place it on the line",
                s.joint
            )));
        }
        let lv = self.length_var(&s.id, travel, false)?;
        let theta = match body.angle {
            None => Angle::Fixed(dir),
            Some(var) => Angle::Var {
                var,
                offset: dir - body.seed_angle,
            },
        };
        let role = Role::Slider {
            slider: s.id.clone(),
            // The ground, or a link between ground pivots, carries it as the ground; a block on
            // the ground is a link of its own.
            on: (body.angle.is_some() || self.block_of.contains_key(s.on.as_str())).then(|| s.on.clone()),
        };
        self.push(s.id.clone(), through, joint, Length::Var(lv), theta, role, dir);
        Ok(())
    }

    /// The direction of a slider's line (rad): toward a joint of its carrier, or at `angle_deg`.
    fn slider_direction(&self, s: &SketchSlider, body: &Body, through: usize) -> Result<f64, ModelError> {
        match (&s.toward, s.angle_deg) {
            (Some(t), None) => {
                let toward = self.find_joint(t, format!("slider `{}`", s.id))?;
                if !body.joints.contains(&toward) {
                    return Err(ModelError::BadSlider {
                        slider: s.id.clone(),
                        message: format!("direction joint `{t}` is not a joint of `{}`", s.on),
                    });
                }
                Ok(self.edge(through, toward, &format!("slider `{}`", s.id))?.1)
            }
            (None, Some(deg)) => {
                Ok(check_number(&format!("slider `{}`", s.id), "angle_deg", deg)?.to_radians())
            }
            _ => Err(ModelError::BadSlider {
                slider: s.id.clone(),
                message: "give exactly one of `toward` (a joint) or `angle_deg` for the line's direction"
                    .into(),
            }),
        }
    }

    /// The last stage: open chains closed by virtual vectors (and their drivers), vector names
    /// made unique, the joints placed (every one reached from the ground), the loops found.
    fn finish(mut self) -> Result<LoopSystem, ModelError> {
        let sketch = self.sketch;
        // The loops found while looking for open chains, when no virtual vector changed them.
        let loops = sketch.close_open_chains(&mut self.system, &self.end_drivers, &mut self.drivers)?;
        let mut system = self.system;
        unique_vector_names(&mut system.vectors, sketch);
        system.drivers = self.drivers.into_iter().flatten().collect();
        let unreached = system.place_joints(None);
        if let Some(&j) = unreached.first() {
            return Err(ModelError::Disconnected(self.joints[j].name.clone()));
        }
        system.loops = loops.unwrap_or_else(|| find_loops(&system));
        if system.loops.is_empty() {
            return Err(ModelError::NoLoops);
        }
        Ok(system)
    }
}
