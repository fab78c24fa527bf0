//! A contact plan: which feet touch the ground at which knots, and where.
//!
//! Knot `t` spans `[t·dt, (t+1)·dt)`. A [`Stance`] holds foot `foot` at
//! `position` over the knots `start..end`; the planner gives it one force
//! per knot of that range. Between two stances of a foot it swings.

use super::PlanError;

/// One foot on the ground at a fixed point over a range of knots.
#[derive(Clone, Debug, PartialEq)]
pub struct Stance {
    /// Index of the foot in [`ContactPlan::feet`].
    pub foot: usize,
    /// First knot in contact.
    pub start: usize,
    /// One past the last knot in contact.
    pub end: usize,
    /// The contact point, in the world frame (m).
    pub position: [f64; 3],
}

/// One foot in the air over the knots `knots`, landing `step` away from
/// where it lifted off (see [`ContactPlan::from_swings`]).
#[derive(Clone, Debug, PartialEq)]
pub struct Swing {
    /// Index of the foot in [`ContactPlan::feet`].
    pub foot: usize,
    /// The knots in the air.
    pub knots: std::ops::Range<usize>,
    /// Landing point minus lift-off point (m).
    pub step: [f64; 3],
}

/// The feet, the horizon and the stances of a motion (see the module
/// documentation).
#[derive(Clone, Debug, PartialEq)]
pub struct ContactPlan {
    feet: Vec<String>,
    knots: usize,
    dt: f64,
    stances: Vec<Stance>,
    /// For each knot, the indices of the stances active there.
    active: Vec<Vec<usize>>,
}

impl ContactPlan {
    /// A plan of `knots` knots of `dt` seconds for the named `feet`.
    ///
    /// # Errors
    /// [`PlanError::Input`] when `dt` is not positive and finite, there are
    /// no knots, a stance names a foot that is not in `feet`, lies outside
    /// `0..knots` or is empty, has a non-finite position, or overlaps
    /// another stance of the same foot.
    pub fn new(feet: Vec<String>, knots: usize, dt: f64, mut stances: Vec<Stance>) -> Result<Self, PlanError> {
        let bad = |m: String| Err(PlanError::Input(m));
        if !(dt.is_finite() && dt > 0.0) {
            return bad(format!("the knot duration dt = {dt} must be positive"));
        }
        if knots == 0 {
            return bad("the plan has no knots".into());
        }
        for (i, s) in stances.iter().enumerate() {
            if s.foot >= feet.len() {
                return bad(format!(
                    "stance {i} is on foot {} but the plan has {} feet",
                    s.foot,
                    feet.len()
                ));
            }
            if s.start >= s.end || s.end > knots {
                return bad(format!(
                    "stance {i} ({}) covers knots {}..{}, which is empty or outside 0..{knots}",
                    feet[s.foot], s.start, s.end
                ));
            }
            if s.position.iter().any(|v| !v.is_finite()) {
                return bad(format!(
                    "stance {i} ({}) has a non-finite position {:?}",
                    feet[s.foot], s.position
                ));
            }
        }
        stances.sort_by_key(|s| (s.foot, s.start));
        for w in stances.windows(2) {
            if w[0].foot == w[1].foot && w[1].start < w[0].end {
                return bad(format!(
                    "two stances of {} overlap: knots {}..{} and {}..{}",
                    feet[w[0].foot], w[0].start, w[0].end, w[1].start, w[1].end
                ));
            }
        }
        stances.sort_by_key(|s| (s.start, s.foot));
        let mut active = vec![Vec::new(); knots];
        for (i, s) in stances.iter().enumerate() {
            for a in &mut active[s.start..s.end] {
                a.push(i);
            }
        }
        Ok(Self {
            feet,
            knots,
            dt,
            stances,
            active,
        })
    }

    /// The plan of a gait given by its swings: every foot stands on its
    /// initial point `feet_start` until its first swing, and after each
    /// swing lands at its previous point moved by the swing's `step` (the
    /// stances are the complements of the swings).
    ///
    /// # Errors
    /// As [`ContactPlan::new`]; also when a swing names an unknown foot, is
    /// empty or outside the horizon, or overlaps another swing of its foot.
    pub fn from_swings(
        feet: Vec<String>,
        feet_start: &[[f64; 3]],
        knots: usize,
        dt: f64,
        swings: &[Swing],
    ) -> Result<Self, PlanError> {
        if feet_start.len() != feet.len() {
            return Err(PlanError::Input(format!(
                "{} initial foot positions for {} feet",
                feet_start.len(),
                feet.len()
            )));
        }
        if let Some(s) = swings.iter().find(|s| s.foot >= feet.len()) {
            return Err(PlanError::Input(format!(
                "a swing is on foot {} but the plan has {} feet",
                s.foot,
                feet.len()
            )));
        }
        let mut stances = Vec::new();
        for (foot, p0) in feet_start.iter().enumerate() {
            let mut own: Vec<&Swing> = swings.iter().filter(|s| s.foot == foot).collect();
            own.sort_by_key(|s| s.knots.start);
            let mut p = *p0;
            let mut start = 0;
            for s in own {
                let r = &s.knots;
                if r.start < start || r.start >= r.end || r.end > knots {
                    return Err(PlanError::Input(format!(
                        "the swing {}..{} of {} is empty, outside 0..{knots} or overlaps the previous one",
                        r.start, r.end, feet[foot]
                    )));
                }
                if r.start > start {
                    stances.push(Stance {
                        foot,
                        start,
                        end: r.start,
                        position: p,
                    });
                }
                for k in 0..3 {
                    p[k] += s.step[k];
                }
                start = r.end;
            }
            if start < knots {
                stances.push(Stance {
                    foot,
                    start,
                    end: knots,
                    position: p,
                });
            }
        }
        Self::new(feet, knots, dt, stances)
    }

    /// The feet's names.
    pub fn feet(&self) -> &[String] {
        &self.feet
    }

    /// Number of knots.
    pub fn knots(&self) -> usize {
        self.knots
    }

    /// Knot duration (s).
    pub fn dt(&self) -> f64 {
        self.dt
    }

    /// The stances, ordered by first knot.
    pub fn stances(&self) -> &[Stance] {
        &self.stances
    }

    /// The indices (into [`Self::stances`]) of the stances active at knot `t`.
    pub fn active(&self, t: usize) -> &[usize] {
        &self.active[t]
    }

    /// Per state `0..=N`, which feet are on the ground (the last state
    /// keeps the last knot's contacts).
    pub fn contact_rows(&self) -> Vec<Vec<bool>> {
        (0..=self.knots)
            .map(|t| {
                (0..self.feet.len())
                    .map(|f| self.in_contact(t.min(self.knots - 1), f))
                    .collect()
            })
            .collect()
    }

    /// Whether foot `foot` is on the ground at knot `t`.
    pub fn in_contact(&self, t: usize, foot: usize) -> bool {
        self.active[t].iter().any(|&i| self.stances[i].foot == foot)
    }
}
