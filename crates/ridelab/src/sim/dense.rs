//! Interpolants of one accepted step, used for output sampling and event location.

/// State between the ends of the last accepted step [t0, t1].
pub trait Dense {
    fn t0(&self) -> f64;
    fn t1(&self) -> f64;
    /// Writes x(t) for t in [t0, t1] into `out`.
    fn eval(&self, t: f64, out: &mut [f64]);
}

/// Cubic Hermite interpolant from the end states and end derivatives (O(h⁴) accurate).
pub struct Hermite<'a> {
    pub t0: f64,
    pub t1: f64,
    pub x0: &'a [f64],
    pub x1: &'a [f64],
    pub f0: &'a [f64],
    pub f1: &'a [f64],
}

impl Dense for Hermite<'_> {
    fn t0(&self) -> f64 {
        self.t0
    }
    fn t1(&self) -> f64 {
        self.t1
    }
    fn eval(&self, t: f64, out: &mut [f64]) {
        let h = self.t1 - self.t0;
        if h == 0.0 {
            out.copy_from_slice(self.x1);
            return;
        }
        let s = (t - self.t0) / h;
        let h00 = (1.0 + 2.0 * s) * (1.0 - s) * (1.0 - s);
        let h10 = s * (1.0 - s) * (1.0 - s);
        let h01 = s * s * (3.0 - 2.0 * s);
        let h11 = s * s * (s - 1.0);
        for (i, o) in out.iter_mut().enumerate() {
            *o = h00 * self.x0[i] + h10 * h * self.f0[i] + h01 * self.x1[i] + h11 * h * self.f1[i];
        }
    }
}

/// The two ends of a step (times, states, derivatives): what a one-step method keeps for
/// Hermite dense output, shared by the methods that use it.
#[derive(Debug, Clone)]
pub struct StepEnds {
    pub t0: f64,
    pub t1: f64,
    pub x0: Vec<f64>,
    pub x1: Vec<f64>,
    pub f0: Vec<f64>,
    pub f1: Vec<f64>,
}

impl StepEnds {
    pub fn new(n: usize) -> Self {
        let z = vec![0.0; n];
        Self {
            t0: 0.0,
            t1: 0.0,
            x0: z.clone(),
            x1: z.clone(),
            f0: z.clone(),
            f1: z,
        }
    }
    /// Makes the end of the step its start.
    pub fn advance(&mut self) {
        std::mem::swap(&mut self.f0, &mut self.f1);
        self.x0.copy_from_slice(&self.x1);
        self.t0 = self.t1;
    }
}

impl Dense for StepEnds {
    fn t0(&self) -> f64 {
        self.t0
    }
    fn t1(&self) -> f64 {
        self.t1
    }
    fn eval(&self, t: f64, out: &mut [f64]) {
        Hermite {
            t0: self.t0,
            t1: self.t1,
            x0: &self.x0,
            x1: &self.x1,
            f0: &self.f0,
            f1: &self.f1,
        }
        .eval(t, out)
    }
}
