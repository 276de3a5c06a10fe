//! The tree-sparse `LᵀDL` factorization of the mass matrix, in place, and the triangular
//! solves against it.

use super::emitter::{Gen, mass_entry};

impl Gen<'_> {
    /// In-place tree-sparse `LᵀDL` of the M entries (Featherstone, RBDA §6.5); then
    /// `mass_matrix{i}_{i}` holds D_i, `mass_matrix{i}_{j}` holds L_ij, and `inv_pivot{i}` = 1 / D_i.
    pub(super) fn factor(&mut self) {
        let t = self.t;
        self.section("factorization M = LᵀDL (in place)");
        for k in (0..t.nv).rev() {
            let anc = &t.path(k)[1..];
            if anc.is_empty() {
                continue;
            }
            self.line(format!("// pivot {k}"));
            self.open("{");
            self.line(format!("let inv_diag = 1.0 / {};", mass_entry(k, k)));
            for &i in anc {
                self.line(format!("let l_entry{i} = {} * inv_diag;", mass_entry(k, i)));
                for &j in &t.path(i) {
                    self.line(format!("{} -= l_entry{i} * {};", mass_entry(i, j), mass_entry(k, j)));
                }
                self.line(format!("{} = l_entry{i};", mass_entry(k, i)));
            }
            self.close();
        }
        for i in 0..t.nv {
            self.line(format!("let inv_pivot{i} = 1.0 / {};", mass_entry(i, i)));
        }
    }

    /// Declare `{name}{i}` for `i` in `support` (ascending, ancestor-closed) holding `rhs(i)`,
    /// then apply `L⁻ᵀ` and, when `full`, `D⁻¹` and `L⁻¹` (together: M⁻¹).
    pub(super) fn solve(&mut self, name: &str, support: &[usize], rhs: &dyn Fn(usize) -> String, full: bool) {
        let t = self.t;
        for &i in support {
            self.line(format!("var {name}{i} = {};", rhs(i)));
        }
        for &i in support.iter().rev() {
            for &j in &t.path(i)[1..] {
                self.line(format!("{name}{j} -= {} * {name}{i};", mass_entry(i, j)));
            }
        }
        if full {
            for &i in support {
                self.line(format!("{name}{i} *= inv_pivot{i};"));
            }
            for &i in support {
                for &j in &t.path(i)[1..] {
                    self.line(format!("{name}{i} -= {} * {name}{j};", mass_entry(i, j)));
                }
            }
        }
    }
}
