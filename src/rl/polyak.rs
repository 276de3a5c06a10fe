//! Polyak averaging of target networks: θ_target ← τ θ + (1 − τ) θ_target, parameter by
//! parameter, for any burn `Module` (the online and target networks share a structure, so their
//! parameters are visited in the same order).

use burn::module::{Module, ModuleMapper, ModuleVisitor, Param};
use burn::tensor::Tensor;

struct Collect(Vec<Tensor<1>>);

impl ModuleVisitor for Collect {
    fn visit_float<const D: usize>(&mut self, param: &Param<Tensor<D>>) {
        let t = param.val();
        let n = t.shape().num_elements();
        self.0.push(t.reshape([n]));
    }
}

struct Blend {
    online: std::vec::IntoIter<Tensor<1>>,
    tau: f64,
}

impl ModuleMapper for Blend {
    fn map_float<const D: usize>(&mut self, param: Param<Tensor<D>>) -> Param<Tensor<D>> {
        let online = self.online.next().expect("online and target networks have the same parameters");
        let tau = self.tau;
        param.map(|t| {
            let shape = t.shape();
            let o: Tensor<D> = online.detach().to_device(&t.device()).reshape(shape);
            (t.detach().mul_scalar(1.0 - tau) + o.mul_scalar(tau)).detach()
        })
    }
}

/// `target` moved towards `online` by `tau` (0: unchanged, 1: copy).
pub fn polyak_update<M: Module>(target: M, online: &M, tau: f64) -> M {
    let mut c = Collect(Vec::new());
    online.visit(&mut c);
    let mut b = Blend { online: c.0.into_iter(), tau };
    let out = target.map(&mut b);
    assert!(b.online.next().is_none(), "online network has more parameters than the target");
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use burn::nn::{Linear, LinearConfig};
    use burn::tensor::Device;

    fn params(m: &Linear) -> Vec<f32> {
        let mut c = Collect(Vec::new());
        m.visit(&mut c);
        c.0.into_iter().flat_map(|t| t.into_data().try_to_vec::<f32>().unwrap()).collect()
    }

    #[test]
    fn polyak_moves_each_parameter_by_tau() {
        let dev = Device::flex();
        let online = LinearConfig::new(4, 3).init(&dev);
        let target = LinearConfig::new(4, 3).init(&dev);
        let (p_on, p_tg) = (params(&online), params(&target));
        assert_eq!(p_on.len(), 4 * 3 + 3);
        let tau = 0.024;
        let moved = polyak_update(target, &online, tau);
        for ((m, o), t) in params(&moved).iter().zip(&p_on).zip(&p_tg) {
            let want = tau as f32 * o + (1.0 - tau as f32) * t;
            assert!((m - want).abs() < 1e-6, "{m} vs {want}");
        }
        let copied = polyak_update(moved, &online, 1.0);
        assert_eq!(params(&copied), p_on);
    }
}
