//! The constraint solve: the Delassus matrix `A = J M⁻¹ Jᵀ` of the rows, regularized, and
//! projected Gauss-Seidel on the row impulses.

use super::emitter::Gen;
use super::rows::Row;

/// Entry (r, s) of the Delassus matrix; the diagonal is the regularized `row{r}_diag`.
fn delassus_entry(r: usize, s: usize) -> String {
    if r == s { format!("row{r}_diag") } else { format!("delassus{}_{}", r.min(s), r.max(s)) }
}

impl Gen<'_> {
    /// `A = Zᵀ D⁻¹ Z` with `Z_r = L⁻ᵀ J_rᵀ` (`row{r}_half_solve{i}`; times D⁻¹:
    /// `row{r}_half_solve_scaled{i}`), then per row the regularized diagonal, its masked inverse
    /// and the residual at zero impulse `row{r}_residual0 = J_r v_free - row{r}_vel_ref`.
    pub(super) fn delassus(&mut self, rows: &[Row]) {
        let nc = self.t.contact_body.len();
        self.section("Delassus matrix A = J M⁻¹ Jᵀ");
        for (r, row) in rows.iter().enumerate() {
            self.line(format!("// row {r}"));
            self.solve(&format!("row{r}_half_solve"), &row.support, &|i| format!("row{r}_jac{i}"), false);
            for &i in &row.support {
                self.line(format!("let row{r}_half_solve_scaled{i} = row{r}_half_solve{i} * inv_pivot{i};"));
            }
        }
        let nrows = rows.len();
        for r in 0..nrows {
            self.line(format!("// row {r}"));
            for s in r..nrows {
                let terms: Vec<String> = rows[r]
                    .support
                    .iter()
                    .filter(|i| rows[s].support.contains(i))
                    .map(|i| format!("row{r}_half_solve_scaled{i} * row{s}_half_solve{i}"))
                    .collect();
                let e = if terms.is_empty() { "0.0".to_string() } else { terms.join(" + ") };
                self.line(format!("let delassus{r}_{s} = {e};"));
            }
            let reg = if r < 3 * nc && r % 3 != 0 { "reg_friction" } else { "reg_normal" };
            // Diagonal with regularization, and its masked inverse.
            self.line(format!("let row{r}_diag = delassus{r}_{r} * (1.0 + {reg});"));
            self.line(format!("let row{r}_inv_diag = row{r}_mask / (row{r}_diag + 1.0 - row{r}_mask);"));
            let jv: Vec<String> =
                rows[r].support.iter().map(|d| format!("row{r}_jac{d} * v_free{d}")).collect();
            self.line(format!("let row{r}_residual0 = {} - row{r}_vel_ref;", jv.join(" + ")));
        }
    }

    /// Projected Gauss-Seidel, warm-started: contacts as blocks (normal, then both tangents
    /// projected on the elliptic cone |λ_t| ≤ μ λ_n), then the limit rows.
    pub(super) fn gauss_seidel(&mut self, rows: &[Row]) {
        let nc = self.t.contact_body.len();
        let nrows = rows.len();
        let residual = |r: usize| {
            let terms: Vec<String> =
                (0..nrows).map(|s| format!("{} * row{s}_impulse", delassus_entry(r, s))).collect();
            format!("row{r}_residual0 + {}", terms.join(" + "))
        };
        if nrows == 0 {
            return;
        }
        self.section("projected Gauss-Seidel");
        self.open("for (var iter = 0u; iter < params.solver_iterations; iter++) {");
        for c in 0..nc {
            let (r0, r1, r2) = (3 * c, 3 * c + 1, 3 * c + 2);
            self.line(format!("// contact {c}: rows {r0}, {r1}, {r2}"));
            self.line(format!(
                "row{r0}_impulse = max(0.0, row{r0}_impulse - ({}) * row{r0}_inv_diag);",
                residual(r0)
            ));
            self.open("{");
            self.line(format!(
                "var tangent_impulse = vec2<f32>(row{r1}_impulse - ({}) * row{r1}_inv_diag, row{r2}_impulse - ({}) * row{r2}_inv_diag);",
                residual(r1),
                residual(r2)
            ));
            self.line(format!("let friction_limit = friction * row{r0}_impulse;"));
            self.line("let tangent_norm = length(tangent_impulse);");
            self.line(
                "tangent_impulse = select(tangent_impulse, tangent_impulse * (friction_limit / max(tangent_norm, 1e-20)), tangent_norm > friction_limit);",
            );
            self.line(format!("row{r1}_impulse = tangent_impulse.x;"));
            self.line(format!("row{r2}_impulse = tangent_impulse.y;"));
            self.close();
        }
        for r in 3 * nc..nrows {
            self.line(format!("// row {r}: joint limit"));
            self.line(format!(
                "row{r}_impulse = max(0.0, row{r}_impulse - ({}) * row{r}_inv_diag);",
                residual(r)
            ));
        }
        self.close();
    }
}
