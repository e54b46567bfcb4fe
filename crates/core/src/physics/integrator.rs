//! Classical RK4 with the steps split at the coefficient jumps (docs/design/physics.md section 4).
//!
//! One output sample `[0, H]` (local time `tau`) is cut into `steps_per_sample` equal steps; a
//! jump of the mesh coefficients (a pair enters or leaves contact, a pair passes the pitch point)
//! becomes a node of its own, except that a regular node closer than `1e-4 h` to a jump is moved
//! onto it. Coefficients at a step end that is a jump are the one-sided limit taken
//! [`ONE_SIDED_OFFSET_S`] inside the smooth piece (an absolute offset: a relative one would drop
//! below the ~1e-15 s rounding of the jump times). Within a sample the driver speed varies
//! linearly from `speed_start_rad_s` to `speed_end_rad_s` and the torque forcing is constant, so
//! the inputs change only at sample boundaries. The eccentricity's force is evaluated at each
//! stage instant from the phase and speed there.

use super::lumped_model::{LumpedModel, MeshCoefficients};

/// Offset of the one-sided coefficient limits from a jump, in seconds.
pub const ONE_SIDED_OFFSET_S: f64 = 1e-12;

/// Regular nodes closer than this fraction of a step to a jump are moved onto it.
pub const SNAP_FRACTION: f64 = 1e-4;

/// One output sample interval as the integrator sees it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SampleSpan {
    /// Mesh phase at the start (driver angle since the reference pair's entry), rad.
    pub phase_rad: f64,
    /// Driver speed at the start, rad/s (> 0).
    pub speed_start_rad_s: f64,
    /// Driver speed at the end, rad/s (> 0).
    pub speed_end_rad_s: f64,
    /// Length of the interval, s.
    pub duration_s: f64,
}

impl SampleSpan {
    /// A span at constant speed.
    pub fn constant_speed(phase_rad: f64, speed_rad_s: f64, duration_s: f64) -> Self {
        Self {
            phase_rad,
            speed_start_rad_s: speed_rad_s,
            speed_end_rad_s: speed_rad_s,
            duration_s,
        }
    }

    #[inline]
    fn acceleration_rad_s2(&self) -> f64 {
        (self.speed_end_rad_s - self.speed_start_rad_s) / self.duration_s
    }

    /// Driver speed at local time `tau_s` (rad/s).
    #[inline]
    pub fn speed_at(&self, tau_s: f64) -> f64 {
        self.speed_start_rad_s + self.acceleration_rad_s2() * tau_s
    }

    /// Mesh phase at local time `tau_s`.
    #[inline]
    pub fn phase_at(&self, tau_s: f64) -> f64 {
        self.phase_rad + tau_s * (self.speed_start_rad_s + 0.5 * self.acceleration_rad_s2() * tau_s)
    }

    /// Phase advance over the whole span (rad).
    pub fn phase_advance_rad(&self) -> f64 {
        0.5 * (self.speed_start_rad_s + self.speed_end_rad_s) * self.duration_s
    }

    /// Local time at which the phase reaches `phase_rad` (assumed within the span).
    fn time_of_phase(&self, phase_rad: f64) -> f64 {
        let advance = phase_rad - self.phase_rad;
        let a = 0.5 * self.acceleration_rad_s2();
        let b = self.speed_start_rad_s;
        if a == 0.0 {
            advance / b
        } else {
            // Stable root of a tau^2 + b tau - advance = 0 with b > 0.
            2.0 * advance / (b + (b * b + 4.0 * a * advance).max(0.0).sqrt())
        }
    }
}

#[derive(Debug, Clone, Copy)]
struct Node {
    tau_s: f64,
    jump: bool,
}

/// The split-step RK4 integrator (allocation-free after the first samples).
#[derive(Debug, Clone)]
pub struct SplitStepRk4 {
    steps_per_sample: u32,
    nodes: Vec<Node>,
    jumps: Vec<f64>,
    scratch: Scratch,
}

/// The RK4 stages' buffers (sized to the model's state on first use).
#[derive(Debug, Clone, Default)]
struct Scratch {
    k1: Vec<f64>,
    k2: Vec<f64>,
    k3: Vec<f64>,
    k4: Vec<f64>,
    stage: Vec<f64>,
}

impl Scratch {
    fn fit(&mut self, n: usize) {
        if self.k1.len() != n {
            for v in [
                &mut self.k1,
                &mut self.k2,
                &mut self.k3,
                &mut self.k4,
                &mut self.stage,
            ] {
                v.clear();
                v.resize(n, 0.0);
            }
        }
    }
}

/// Coefficients of the three RK4 stage instants of one step.
#[derive(Clone, Copy)]
struct StepCoefficients {
    length_s: f64,
    start: MeshCoefficients,
    middle: MeshCoefficients,
    end: MeshCoefficients,
}

impl SplitStepRk4 {
    /// An integrator with `steps_per_sample` regular steps per output sample (>= 1).
    pub fn new(steps_per_sample: u32) -> Self {
        Self {
            steps_per_sample: steps_per_sample.max(1),
            nodes: Vec::with_capacity(steps_per_sample as usize + 8),
            jumps: Vec::with_capacity(8),
            scratch: Scratch::default(),
        }
    }

    /// Regular steps per output sample.
    pub fn steps_per_sample(&self) -> u32 {
        self.steps_per_sample
    }

    /// Fills `self.nodes` for `span`.
    fn plan(&mut self, model: &LumpedModel, span: &SampleSpan) {
        let m = self.steps_per_sample as usize;
        let h_s = span.duration_s / m as f64;
        self.nodes.clear();
        self.nodes.extend((0..=m).map(|j| Node {
            tau_s: if j == m {
                span.duration_s
            } else {
                j as f64 * h_s
            },
            jump: false,
        }));
        // Jump instants in the span (including ones that fall on its ends).
        self.jumps.clear();
        let cycle = model.mesh_angle_rad();
        let end_phase = span.phase_rad + span.phase_advance_rad();
        let slack = 4.0 * ONE_SIDED_OFFSET_S * span.speed_start_rad_s.max(span.speed_end_rad_s);
        let first = ((span.phase_rad - slack) / cycle).floor() as i64;
        let last = ((end_phase + slack) / cycle).floor() as i64;
        for cycle_index in first..=last {
            for &fraction in &model.jump_phases().fractions {
                let angle = (cycle_index as f64 + fraction) * cycle;
                if angle >= span.phase_rad - slack && angle <= end_phase + slack {
                    self.jumps.push(span.time_of_phase(angle));
                }
            }
        }
        let boundary = 2.0 * ONE_SIDED_OFFSET_S;
        for &tau in &self.jumps {
            if tau < boundary {
                self.nodes[0].jump = true;
            } else if span.duration_s - tau < boundary {
                self.nodes[m].jump = true;
            } else {
                let nearest = ((tau / h_s).round() as usize).min(m);
                if nearest > 0
                    && nearest < m
                    && (self.nodes[nearest].tau_s - tau).abs() < SNAP_FRACTION * h_s
                    && !self.nodes[nearest].jump
                {
                    self.nodes[nearest] = Node {
                        tau_s: tau,
                        jump: true,
                    };
                } else {
                    self.nodes.push(Node {
                        tau_s: tau,
                        jump: true,
                    });
                }
            }
        }
        if self.nodes.len() > m + 1 {
            self.nodes.sort_by(|a, b| a.tau_s.total_cmp(&b.tau_s));
        }
    }

    /// The coefficients of the step from `start` to `end`. `previous` is the step before it:
    /// at a regular node its end coefficients are this step's start ones (the same instant;
    /// at a jump the two sides differ), so they are not evaluated again.
    fn step_coefficients(
        model: &LumpedModel,
        span: &SampleSpan,
        start: Node,
        end: Node,
        previous: Option<&StepCoefficients>,
    ) -> StepCoefficients {
        let offset = |jump: bool| if jump { ONE_SIDED_OFFSET_S } else { 0.0 };
        let at =
            |tau_s: f64| model.coefficients_at_speed(span.phase_at(tau_s), span.speed_at(tau_s));
        let start_coefficients = match previous {
            Some(previous) if !start.jump => previous.end,
            _ => at(start.tau_s + offset(start.jump)),
        };
        StepCoefficients {
            length_s: end.tau_s - start.tau_s,
            start: start_coefficients,
            middle: at(0.5 * (start.tau_s + end.tau_s)),
            end: at(end.tau_s - offset(end.jump)),
        }
    }

    /// The coefficients of each step between consecutive `nodes`, in order.
    fn steps<'a>(
        model: &'a LumpedModel,
        span: &'a SampleSpan,
        nodes: &'a [Node],
    ) -> impl Iterator<Item = StepCoefficients> + 'a {
        nodes.windows(2).scan(
            None,
            move |previous: &mut Option<StepCoefficients>, pair| {
                let c = Self::step_coefficients(model, span, pair[0], pair[1], previous.as_ref());
                *previous = Some(c);
                Some(c)
            },
        )
    }

    /// `c` without the eccentricity's force (the homogeneous part of the model).
    fn without_transmission_error(c: &StepCoefficients) -> StepCoefficients {
        let free = |m: MeshCoefficients| MeshCoefficients {
            transmission_error_force_n: 0.0,
            ..m
        };
        StepCoefficients {
            length_s: c.length_s,
            start: free(c.start),
            middle: free(c.middle),
            end: free(c.end),
        }
    }

    #[inline]
    fn rk4_step(
        model: &LumpedModel,
        c: &StepCoefficients,
        z: &mut [f64],
        forcing_mps2: f64,
        s: &mut Scratch,
    ) {
        let h = c.length_s;
        model.derivative_into(&c.start, z, forcing_mps2, &mut s.k1);
        axpy(z, 0.5 * h, &s.k1, &mut s.stage);
        model.derivative_into(&c.middle, &s.stage, forcing_mps2, &mut s.k2);
        axpy(z, 0.5 * h, &s.k2, &mut s.stage);
        model.derivative_into(&c.middle, &s.stage, forcing_mps2, &mut s.k3);
        axpy(z, h, &s.k3, &mut s.stage);
        model.derivative_into(&c.end, &s.stage, forcing_mps2, &mut s.k4);
        for (i, zi) in z.iter_mut().enumerate() {
            *zi += h / 6.0 * (s.k1[i] + 2.0 * (s.k2[i] + s.k3[i]) + s.k4[i]);
        }
    }

    /// Whether the steps of `span` are the regular ones (no node moved or added for a jump):
    /// then the step lengths are those of every other such span.
    pub fn regular_steps(&mut self, model: &LumpedModel, span: &SampleSpan) -> bool {
        self.plan(model, span);
        let m = self.steps_per_sample as usize;
        let h_s = span.duration_s / m as f64;
        self.nodes.len() == m + 1
            && self.nodes.iter().enumerate().all(|(j, node)| {
                node.tau_s
                    == if j == m {
                        span.duration_s
                    } else {
                        j as f64 * h_s
                    }
            })
    }

    /// Coefficients at the start of `span` (right-hand limit): those the output at the sample
    /// instant uses.
    pub fn start_coefficients(
        &mut self,
        model: &LumpedModel,
        span: &SampleSpan,
    ) -> MeshCoefficients {
        self.plan(model, span);
        let offset = if self.nodes[0].jump {
            ONE_SIDED_OFFSET_S
        } else {
            0.0
        };
        model.coefficients_at_speed(span.phase_at(offset), span.speed_at(offset))
    }

    /// Advances `state` over `span` with constant torque forcing `forcing_mps2` of `u''`.
    /// Returns the coefficients at the start of the span (right-hand limit).
    pub fn advance(
        &mut self,
        model: &LumpedModel,
        span: &SampleSpan,
        state: &mut [f64],
        forcing_mps2: f64,
    ) -> MeshCoefficients {
        self.plan(model, span);
        self.scratch.fit(state.len());
        let mut first = None;
        for c in Self::steps(model, span, &self.nodes) {
            if first.is_none() {
                first = Some(c.start);
            }
            Self::rk4_step(model, &c, state, forcing_mps2, &mut self.scratch);
        }
        first.expect("a span has at least one step")
    }

    /// Applies the same steps as [`Self::advance`] to several columns at once, each with its own
    /// torque forcing and with or without the eccentricity's force (used to build transition
    /// maps: the identity columns with neither, one column with forcing 1, and with an
    /// eccentricity one zero column with its force alone). Returns the start coefficients and
    /// whether any stage saw a pair with a cracked tooth, and one with a faulted tooth.
    pub fn advance_columns(
        &mut self,
        model: &LumpedModel,
        span: &SampleSpan,
        columns: &mut [Vec<f64>],
        forcings_mps2: &[f64],
        transmission_error: &[bool],
    ) -> (MeshCoefficients, bool, bool) {
        self.plan(model, span);
        self.scratch.fit(model.state_len());
        let mut first = None;
        let (mut cracked, mut faulted) = (false, false);
        let touches = |c: &MeshCoefficients, has: &dyn Fn(i64) -> bool| {
            (0..c.pairs_in_contact as usize).any(|p| has(c.pair_index[p]))
        };
        let has_crack = |pair| model.pair_has_cracked_tooth(pair);
        let has_fault = |pair| model.pair_has_faulted_tooth(pair);
        for c in Self::steps(model, span, &self.nodes) {
            cracked |= touches(&c.start, &has_crack)
                || touches(&c.middle, &has_crack)
                || touches(&c.end, &has_crack);
            faulted |= touches(&c.start, &has_fault)
                || touches(&c.middle, &has_fault)
                || touches(&c.end, &has_fault);
            if first.is_none() {
                first = Some(c.start);
            }
            let free = Self::without_transmission_error(&c);
            for ((column, &forcing), &error) in columns
                .iter_mut()
                .zip(forcings_mps2)
                .zip(transmission_error)
            {
                let c = if error { &c } else { &free };
                Self::rk4_step(model, c, column, forcing, &mut self.scratch);
            }
        }
        (
            first.expect("a span has at least one step"),
            cracked,
            faulted,
        )
    }
}

/// `out = z + a k`.
#[inline(always)]
fn axpy(z: &[f64], a: f64, k: &[f64], out: &mut [f64]) {
    for ((o, zi), ki) in out.iter_mut().zip(z).zip(k) {
        *o = zi + a * ki;
    }
}
