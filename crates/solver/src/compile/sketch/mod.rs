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

mod bodies;
mod drivers;

use super::graph::find_loops;
use crate::error::ModelError;
use crate::format::{
    GROUND, MIN_RELATIVE_LENGTH, MIN_SIZE, Sketch, SketchSlider, check_count, check_ids, check_number,
};
use crate::system::{Angle, AngleVar, Driver, Joint, JointId, Length, LoopSystem, Role, Vector};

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
    angle: Option<AngleVar>,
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
        self.defaulted().map(|(_, system)| system)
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
        crate::format::check_shapes(self)?;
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
        if size > 0.0 && size < MIN_SIZE {
            return Err(ModelError::SketchTooSmall { size, min: MIN_SIZE });
        }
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
                ..LoopSystem::default()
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
        // The length from the larger coordinate, so that tiny sketches' squares do not underflow.
        let r = d.length();
        if r > 0.0 && r.is_finite() && !(r > self.min_len) && self.size * MIN_RELATIVE_LENGTH > r {
            return Err(ModelError::TooShort {
                item: item.to_string(),
                from: self.joints[a].name.clone(),
                to: self.joints[b].name.clone(),
                length: r,
                size: self.size,
                ratio: MIN_RELATIVE_LENGTH,
            });
        }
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

    /// The ground: a star of fixed vectors from the first ground joint, and the frame as a body.
    fn ground(&mut self) -> Result<(), ModelError> {
        let g0 = self.grounds[0];
        for &g in &self.grounds[1..] {
            let (r, theta) = self.edge(g0, g, "ground")?;
            self.system.vectors.push(Vector {
                name: format!("ground:{}", self.joints[g].name),
                from: Some(JointId(g0)),
                to: Some(JointId(g)),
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
