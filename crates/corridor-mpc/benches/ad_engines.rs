//! The benchmark that chose the AD engine: derivatives of one RK4 step of the kinematic
//! bicycle (6 stage inputs, 4 outputs) — what the transcription computes N times per
//! Jacobian and per Hessian — with our own static dual numbers (`corridor_mpc::ad`) and
//! with num-dual's static-size `DualSVec64<6>` / `Dual2SVec64<6>`.
//!
//! num-dual's types reach the model through a newtype implementing
//! `corridor_models::Scalar` (the orphan rule forbids implementing a foreign trait for a
//! foreign type here); the wrapper forwards every operation and costs nothing.

#![allow(missing_docs)] // criterion_group! generates undocumented public functions

use corridor_models::{rk4_step, KinematicBicycle, Scalar};
use corridor_mpc::ad::{Dual, Dual2};
use criterion::{black_box, criterion_group, criterion_main, Criterion};
use num_dual::{Dual2SVec64, DualNum, DualSVec64, DualStruct};
use std::ops::{Add, Div, Mul, Neg, Sub};
use std::time::Duration;

#[derive(Clone, Copy, Debug)]
struct Nd<T>(T);

macro_rules! forward {
    ($tr:ident, $m:ident) => {
        impl<T: DualNum<Primitive = f64> + Copy> $tr for Nd<T> {
            type Output = Self;
            #[inline]
            fn $m(self, o: Self) -> Self {
                Nd($tr::$m(self.0, o.0))
            }
        }
        impl<T: DualNum<Primitive = f64> + Copy> $tr<f64> for Nd<T> {
            type Output = Self;
            #[inline]
            fn $m(self, o: f64) -> Self {
                Nd($tr::$m(self.0, o))
            }
        }
    };
}
forward!(Add, add);
forward!(Sub, sub);
forward!(Mul, mul);
forward!(Div, div);

impl<T: DualNum<Primitive = f64> + Copy> Neg for Nd<T> {
    type Output = Self;
    #[inline]
    fn neg(self) -> Self {
        Nd(-self.0)
    }
}

impl<T: DualNum<Primitive = f64> + DualStruct<Real = f64> + Copy + std::fmt::Debug> Scalar
    for Nd<T>
{
    fn constant(c: f64) -> Self {
        Nd(T::from(c))
    }
    fn value(&self) -> f64 {
        self.0.re()
    }
    fn sin(self) -> Self {
        Nd(self.0.sin())
    }
    fn cos(self) -> Self {
        Nd(self.0.cos())
    }
    fn sin_cos(self) -> (Self, Self) {
        let (s, c) = self.0.sin_cos();
        (Nd(s), Nd(c))
    }
    fn tan(self) -> Self {
        Nd(self.0.tan())
    }
    fn atan(self) -> Self {
        Nd(self.0.atan())
    }
    fn atan2(self, x: Self) -> Self {
        Nd(self.0.atan2(x.0))
    }
    fn sqrt(self) -> Self {
        Nd(self.0.sqrt())
    }
    fn exp(self) -> Self {
        Nd(self.0.exp())
    }
    fn ln(self) -> Self {
        Nd(self.0.ln())
    }
    fn tanh(self) -> Self {
        Nd(self.0.tanh())
    }
    fn powi(self, n: i32) -> Self {
        Nd(self.0.powi(n))
    }
}

const S: [f64; 6] = [12.0, 0.4, 0.1, 9.5, 0.3, 0.05];
const DT: f64 = 0.075;

fn step<T: Scalar>(s: [T; 6]) -> [T; 4] {
    rk4_step(
        &KinematicBicycle::paper(),
        &[s[0], s[1], s[2], s[3]],
        &[s[4], s[5]],
        DT,
    )
}

fn bench(c: &mut Criterion) {
    let mut g = c.benchmark_group("rk4_step");
    g.bench_function("f64", |b| b.iter(|| step(black_box(S))));
    g.bench_function("jacobian/own Dual<6>", |b| {
        b.iter(|| {
            let s = black_box(S);
            step(std::array::from_fn(|i| Dual::<6>::variable(s[i], i)))
        })
    });
    g.bench_function("jacobian/num-dual DualSVec64<6>", |b| {
        b.iter(|| {
            let s = black_box(S);
            step(std::array::from_fn(|i| {
                Nd(DualSVec64::<6>::from_re(s[i]).derivative(i))
            }))
        })
    });
    g.bench_function("hessian/own Dual2<6>", |b| {
        b.iter(|| {
            let s = black_box(S);
            step(std::array::from_fn(|i| Dual2::<6>::variable(s[i], i)))
        })
    });
    g.bench_function("hessian/num-dual Dual2SVec64<6>", |b| {
        b.iter(|| {
            let s = black_box(S);
            step(std::array::from_fn(|i| {
                Nd(Dual2SVec64::<6>::from_re(s[i]).derivative(i))
            }))
        })
    });
    g.finish();
}

criterion_group! {
    name = benches;
    config = Criterion::default()
        .warm_up_time(Duration::from_millis(500))
        .measurement_time(Duration::from_secs(2))
        .sample_size(40);
    targets = bench
}
criterion_main!(benches);
