//! Tooth compliances by the potential-energy method (docs/design/physics.md sections 2 and 3).
//!
//! Bending, shear and axial compliance of one tooth loaded on its involute are integrals over
//! the sections between the contact point and the root. With the load angle `a1` fixed, the
//! bending arm is linear in the section height `y`, so every integral is a combination of four
//! section moments that depend on the tooth (and its crack) only:
//!
//! ```text
//! M0 = int 12/H^3 dy,  M1 = int 12 y'/H^3 dy,  M2 = int 12 y'^2/H^3 dy,  N = int 1/H dy
//! 1/k_b = (P^2 M0 - 2 P c M1 + c^2 M2) / (E W),   P = c (y_c - y_b) - s h_c
//! 1/k_s = 1.2 c^2 N / (G W),                      1/k_a = s^2 N / (E W)
//! ```
//!
//! with `c = cos a1`, `s = sin a1`, `y' = y - y_b` (heights from the base-circle point, which
//! keeps the cancellation in the bending sum small) and `H` the section's full thickness. A
//! [`SectionMoments`] table holds the moments from any section down to the root as Gauss-Legendre
//! panel sums plus a suffix sum, so a new crack costs one pass over the panels (a few hundred
//! integrand evaluations) and each load position one partial panel.

use std::f64::consts::PI;
use std::num::NonZeroUsize;

use gauss_quad::GaussLegendre;

use super::involute::GearGeometry;
use super::params::MaterialParams;
use super::tooth_fault::FlankDamage;

/// Quadrature resolution of the section-moment tables.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Quadrature {
    /// Gauss-Legendre nodes per panel.
    pub nodes_per_panel: usize,
    /// Panels per smooth segment of the tooth (healthy part, cracked part).
    pub panels_per_segment: usize,
}

impl Default for Quadrature {
    /// 8 nodes x 8 panels per segment: converged to ~1e-14 relative (see the convergence test).
    fn default() -> Self {
        Self {
            nodes_per_panel: 8,
            panels_per_segment: 8,
        }
    }
}

/// Gauss-Legendre nodes and weights on [-1, 1].
#[derive(Debug, Clone)]
pub struct GaussRule {
    nodes: Vec<f64>,
    weights: Vec<f64>,
}

impl GaussRule {
    /// A rule with `n` nodes (n >= 1).
    pub fn new(n: usize) -> Self {
        let rule = GaussLegendre::new(NonZeroUsize::new(n.max(1)).expect("n >= 1"));
        let (nodes, weights) = rule.as_node_weight_pairs().iter().copied().unzip();
        Self { nodes, weights }
    }

    /// Integrates `f` over [a, b], accumulating four components at once.
    #[inline]
    fn integrate4(&self, a: f64, b: f64, mut f: impl FnMut(f64) -> [f64; 4]) -> [f64; 4] {
        let half = 0.5 * (b - a);
        let mid = 0.5 * (b + a);
        let mut sum = [0.0; 4];
        for (x, w) in self.nodes.iter().zip(&self.weights) {
            let v = f(mid + half * x);
            for k in 0..4 {
                sum[k] += w * v[k];
            }
        }
        sum.map(|s| s * half)
    }

    /// Integrates a scalar `f` over [a, b].
    pub fn integrate(&self, a: f64, b: f64, mut f: impl FnMut(f64) -> f64) -> f64 {
        let half = 0.5 * (b - a);
        let mid = 0.5 * (b + a);
        let sum: f64 = self
            .nodes
            .iter()
            .zip(&self.weights)
            .map(|(x, w)| w * f(mid + half * x))
            .sum();
        sum * half
    }
}

/// The four section moments `[M0, M1, M2, N]` per unit face width (see the module docs).
pub type Moments = [f64; 4];

/// A straight root crack seen by one tooth's sections: the parallel-line rule of Tian 2004 /
/// Chaari et al. 2009 (docs/design/physics.md section 3).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CrackSection {
    /// h_q = h_root - q0 sin(alpha_c): distance of the crack tip from the centre line, negative
    /// once the crack end is past it.
    pub crack_offset_m: f64,
    /// Half thickness at the crack mouth (the root of the modelled cantilever).
    pub root_half_thickness_m: f64,
}

impl CrackSection {
    /// Full thickness of a section whose healthy half thickness is `half_m`.
    ///
    /// The material on the cracked side beyond the line through the crack tip parallel to the
    /// centre line carries no load: `H = h + h_q` where `h > h_q`. That rule as printed also
    /// shaves the few micrometres by which the involute bulges above the root thickness just
    /// above the base circle, so a crack of depth 0+ would differ from the healthy tooth (by
    /// ~1e-4 in stiffness for the seed gears). Here the removed strip is measured from
    /// `min(h, h_root)`, which is the printed rule wherever `h <= h_root` (all of the tooth but
    /// that bulge), makes `q0 = 0` exactly the healthy tooth, and is continuous in `q0`.
    #[inline]
    pub fn thickness_m(&self, half_m: f64) -> f64 {
        2.0 * half_m - (half_m.min(self.root_half_thickness_m) - self.crack_offset_m).max(0.0)
    }
}

/// Section-moment table of one tooth, healthy or with one straight root crack.
#[derive(Debug, Clone)]
pub struct SectionMoments {
    base_radius_m: f64,
    base_half_angle_rad: f64,
    base_point_height_m: f64,
    tip_alpha_rad: f64,
    crack: Option<CrackSection>,
    /// A spall, pits or a chip on the loaded flank (never together with a crack).
    damage: Option<FlankDamage>,
    /// Panel edges in increasing alpha (tip to root); `edges.len() = panels + 1`.
    edges: Vec<f64>,
    /// Tian's alpha of the kinks of the section thickness (where h = h_q and h = h_root): the
    /// compliance as a function of the load position has a kink where the load passes them.
    kinks: Vec<f64>,
    /// `suffix[i]` = moments of panels `i..` plus the root extension.
    suffix: Vec<Moments>,
    rule: GaussRule,
}

impl SectionMoments {
    /// Builds the table for a gear's tooth, healthy (`crack = None`) or cracked. The caller
    /// checks that the remaining ligament is positive under every load position.
    pub fn new(gear: &GearGeometry, crack: Option<CrackSection>, quadrature: Quadrature) -> Self {
        Self::build(gear, crack, None, quadrature)
    }

    /// Builds the table for a tooth with a spall, pits or a chip (docs/design/faults.md).
    pub(crate) fn with_damage(
        gear: &GearGeometry,
        damage: FlankDamage,
        quadrature: Quadrature,
    ) -> Self {
        Self::build(gear, None, Some(damage), quadrature)
    }

    fn build(
        gear: &GearGeometry,
        crack: Option<CrackSection>,
        damage: Option<FlankDamage>,
        quadrature: Quadrature,
    ) -> Self {
        let tip = gear.tip_alpha_rad;
        let root = gear.root_alpha_rad;
        // The section thickness has kinks where h = h_q (the end of the cracked region, g_c) and
        // where h = h_root; both lie on the tip side of alpha = 0, where h rises monotonically
        // from the tip (h peaks at alpha = 0). Panels break there so each panel is smooth.
        let mut breaks = Vec::new();
        if let Some(crack) = crack {
            let upper = 0.0_f64.min(root);
            for level in [crack.crack_offset_m, crack.root_half_thickness_m] {
                if gear.half_thickness_m(tip) < level && gear.half_thickness_m(upper) > level {
                    breaks.push(bisect_increasing(
                        |a| gear.half_thickness_m(a) - level,
                        tip,
                        upper,
                    ));
                }
            }
        }
        if let Some(damage) = &damage {
            // The flank point at Tian's alpha has roll distance r_b (alpha_2 - alpha).
            breaks.extend(
                damage
                    .breaks_roll_m()
                    .into_iter()
                    .map(|roll| gear.base_half_angle_rad - roll / gear.base_radius_m),
            );
        }
        breaks.retain(|&b| b > tip && b < root);
        breaks.sort_by(f64::total_cmp);
        breaks.dedup();
        let kinks = breaks.clone();
        let panels = quadrature.panels_per_segment.max(1);
        let thickness = |a: f64| match crack {
            Some(c) => c.thickness_m(gear.half_thickness_m(a)),
            None => 2.0 * gear.half_thickness_m(a),
        };
        let mut edges = vec![tip];
        let mut from = tip;
        for to in breaks.into_iter().chain(std::iter::once(root)) {
            // A deep crack past the centre line leaves a thin ligament at the tip, where
            // 1/H^3 grows steeply: grade panels geometrically towards the tip so that each
            // panel sees a thickness change of at most about a quarter of its own.
            let ratio = thickness(from) / thickness(to).max(f64::MIN_POSITIVE);
            let middle = from + 0.5 * (to - from);
            let uniform_from = if ratio < 0.5 {
                let levels = (1.0 / ratio).log2().ceil() as i32 + 2;
                for k in (1..=levels).rev() {
                    edges.push(from + (to - from) * 0.5f64.powi(k));
                }
                middle
            } else {
                from
            };
            for i in 1..=panels {
                edges.push(uniform_from + (to - uniform_from) * (i as f64) / (panels as f64));
            }
            from = to;
        }
        let mut table = Self {
            base_radius_m: gear.base_radius_m,
            base_half_angle_rad: gear.base_half_angle_rad,
            base_point_height_m: gear.base_point_height_m(),
            tip_alpha_rad: tip,
            crack,
            damage,
            kinks,
            suffix: Vec::new(),
            rule: GaussRule::new(quadrature.nodes_per_panel),
            edges,
        };
        let extension = table.root_extension_moments(gear);
        let panel_count = table.edges.len() - 1;
        let mut suffix = vec![[0.0; 4]; panel_count + 1];
        suffix[panel_count] = extension;
        for i in (0..panel_count).rev() {
            let panel = table.integrate_involute(table.edges[i], table.edges[i + 1]);
            for k in 0..4 {
                suffix[i][k] = suffix[i + 1][k] + panel[k];
            }
        }
        table.suffix = suffix;
        table
    }

    #[inline]
    fn thickness_m(&self, half_m: f64) -> f64 {
        match &self.crack {
            Some(crack) => crack.thickness_m(half_m),
            None => 2.0 * half_m,
        }
    }

    /// Moments of the straight extension of constant thickness between root and base circle.
    fn root_extension_moments(&self, gear: &GearGeometry) -> Moments {
        let length = gear.root_extension_m();
        if length <= 0.0 {
            return [0.0; 4];
        }
        let thickness = self.thickness_m(gear.root_half_thickness_m());
        let inv_cube = 12.0 / thickness.powi(3);
        // y' runs from -length (root circle) to 0 (base circle).
        [
            inv_cube * length,
            -inv_cube * length * length / 2.0,
            inv_cube * length.powi(3) / 3.0,
            length / thickness,
        ]
    }

    #[inline]
    fn integrand(&self, alpha: f64) -> Moments {
        let (sin_a, cos_a) = alpha.sin_cos();
        let lever = self.base_half_angle_rad - alpha;
        let r_b = self.base_radius_m;
        let half = r_b * (sin_a + lever * cos_a);
        let height = r_b * (cos_a - lever * sin_a) - self.base_point_height_m;
        let dy = r_b * lever * cos_a;
        let thickness = self.thickness_m(half);
        if let Some(damage) = &self.damage {
            let strip = damage.removed_at(r_b * lever);
            let (area, inertia) = damage.section_per_width(thickness, strip);
            let m0 = dy / inertia;
            let m1 = m0 * height;
            return [m0, m1, m1 * height, dy / area];
        }
        let m0 = 12.0 * dy / (thickness * thickness * thickness);
        let m1 = m0 * height;
        [m0, m1, m1 * height, dy / thickness]
    }

    fn integrate_involute(&self, from: f64, to: f64) -> Moments {
        self.rule.integrate4(from, to, |a| self.integrand(a))
    }

    /// Tian's alpha of the kinks of this tooth's section thickness (none when healthy).
    pub fn kinks_alpha_rad(&self) -> &[f64] {
        &self.kinks
    }

    /// Moments of all sections from Tian's parameter `alpha` (the loaded section) down to the
    /// root, per unit face width.
    pub fn moments_below(&self, alpha_rad: f64) -> Moments {
        let alpha = alpha_rad.max(self.tip_alpha_rad);
        let last = self.edges.len() - 1;
        // Panels are uniform within each segment; a binary search is branch-cheap for ~16 edges.
        let panel = match self.edges.partition_point(|&edge| edge <= alpha) {
            0 => 0,
            i => (i - 1).min(last - 1),
        };
        let partial = self.integrate_involute(alpha, self.edges[panel + 1]);
        let rest = &self.suffix[panel + 1];
        [
            partial[0] + rest[0],
            partial[1] + rest[1],
            partial[2] + rest[2],
            partial[3] + rest[3],
        ]
    }

    /// Bending, shear and axial compliance (m/N) of the tooth loaded at load angle `a1`, for the
    /// full face width `face_width_m`.
    pub fn compliances(
        &self,
        load_angle_rad: f64,
        face_width_m: f64,
        material: &MaterialParams,
    ) -> BeamCompliance {
        let a1 = load_angle_rad;
        let a2 = self.base_half_angle_rad;
        let r_b = self.base_radius_m;
        let (s, c) = a1.sin_cos();
        let y_c = r_b * (c + (a1 + a2) * s) - self.base_point_height_m;
        let h_c = r_b * ((a1 + a2) * c - s);
        let [m0, m1, m2, n] = self.moments_below(-a1);
        let p = c * y_c - s * h_c;
        let e = material.youngs_modulus_pa;
        let g = material.shear_modulus_pa();
        let w = face_width_m;
        BeamCompliance {
            bending_m_per_n: (p * p * m0 - 2.0 * p * c * m1 + c * c * m2) / (e * w),
            shear_m_per_n: 1.2 * c * c * n / (g * w),
            axial_m_per_n: s * s * n / (e * w),
        }
    }
}

/// Finds the root of a function that increases on [lo, hi] (f(lo) < 0 < f(hi)).
fn bisect_increasing(f: impl Fn(f64) -> f64, mut lo: f64, mut hi: f64) -> f64 {
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if mid <= lo || mid >= hi {
            break;
        }
        if f(mid) < 0.0 {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    0.5 * (lo + hi)
}

/// The beam compliances of one tooth (m/N).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BeamCompliance {
    /// Bending compliance 1/k_b.
    pub bending_m_per_n: f64,
    /// Shear compliance 1/k_s.
    pub shear_m_per_n: f64,
    /// Axial compression compliance 1/k_a.
    pub axial_m_per_n: f64,
}

impl BeamCompliance {
    /// 1/k_b + 1/k_s + 1/k_a.
    pub fn total_m_per_n(&self) -> f64 {
        self.bending_m_per_n + self.shear_m_per_n + self.axial_m_per_n
    }
}

/// Hertzian contact compliance of a steel spur pair, load independent (Yang & Sun 1985):
/// 1/k_h = 4 (1 - nu^2) / (pi E W).
pub fn hertz_compliance_m_per_n(material: &MaterialParams, face_width_m: f64) -> f64 {
    4.0 * (1.0 - material.poisson_ratio.powi(2)) / (PI * material.youngs_modulus_pa * face_width_m)
}

/// Sainsot, Velex & Duverger 2004 (J. Mech. Des. 126:748) fillet-foundation coefficients:
/// rows L*, M*, P*, Q*; columns A..F of X* = A/theta_f^2 + B h_f^2 + C h_f/theta_f + D/theta_f +
/// E h_f + F (docs/design/physics.md section 2; seed Table 1 is the same table, rounded).
pub const SAINSOT_COEFFICIENTS: [[f64; 6]; 4] = [
    [-5.574e-5, -1.9986e-3, -2.3015e-4, 4.7702e-3, 0.0271, 6.8045],
    [60.111e-5, 28.100e-3, -83.431e-4, -9.9256e-3, 0.1624, 0.9086],
    [-50.952e-5, 185.50e-3, 0.0538e-4, 53.300e-3, 0.2895, 0.9236],
    [
        -6.2042e-5, 9.0889e-3, -4.0964e-4, 7.8297e-3, -0.1472, 0.6904,
    ],
];

/// The fillet-foundation model of one gear (Sainsot et al. 2004).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FilletFoundation {
    /// L*, M*, P*, Q* evaluated for this gear's h_f and theta_f.
    pub coefficients: [f64; 4],
    base_radius_m: f64,
    root_radius_m: f64,
    /// S_f = 2 r_f theta_f, the tooth root thickness on the root circle.
    root_chord_m: f64,
}

impl FilletFoundation {
    /// The foundation of `gear`: h_f = r_f / r_int, theta_f from the rack-generated fillet.
    pub fn new(gear: &GearGeometry) -> Self {
        let h_f = gear.root_radius_m / gear.bore_radius_m;
        let theta_f = gear.fillet_half_angle_rad;
        let coefficients = SAINSOT_COEFFICIENTS.map(|[a, b, c, d, e, f]| {
            a / (theta_f * theta_f) + b * h_f * h_f + c * h_f / theta_f + d / theta_f + e * h_f + f
        });
        Self {
            coefficients,
            base_radius_m: gear.base_radius_m,
            root_radius_m: gear.root_radius_m,
            root_chord_m: 2.0 * gear.root_radius_m * theta_f,
        }
    }

    /// Foundation compliance (m/N) at load angle `a1`:
    /// cos^2 a1 / (W E) [L* (u_f/S_f)^2 + M* (u_f/S_f) + P* (1 + Q* tan^2 a1)].
    pub fn compliance_m_per_n(
        &self,
        load_angle_rad: f64,
        face_width_m: f64,
        material: &MaterialParams,
    ) -> f64 {
        let [l, m, p, q] = self.coefficients;
        let c = load_angle_rad.cos();
        let t = load_angle_rad.tan();
        // The load line crosses the tooth centre line at R_b / cos(a1) from the gear centre.
        let u_f = self.base_radius_m / c - self.root_radius_m;
        let ratio = u_f / self.root_chord_m;
        c * c / (face_width_m * material.youngs_modulus_pa)
            * (l * ratio * ratio + m * ratio + p * (1.0 + q * t * t))
    }
}
