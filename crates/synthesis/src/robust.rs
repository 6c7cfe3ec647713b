//! Robust H-infinity design of the seed's section 6: an unmodelled-dynamics input f appended
//! to the exogenous inputs, `W = [w; f]`, `B1 <- [B1 Bf]` (seed eq. 18-23, read as docs/SEED.md says).

use faer::Mat;
use plumb_lti::StateSpace;

use crate::SynthesisError;
use plumb_dense::check_finite;

/// Appends the input f (columns of `bf`, n x nf) after the existing exogenous inputs w and
/// before the controls u, with optional direct feeds `d1f` (nz x nf) to z and `d2f`
/// (ny x nf) to y (zero when `None`). The new inputs are named "f" (or "f1", "f2", ... for
/// several). Same `nmeas`, `ncon` afterwards.
pub fn add_unmodelled_input(
    p: &StateSpace,
    nmeas: usize,
    ncon: usize,
    bf: &Mat<f64>,
    d1f: Option<&Mat<f64>>,
    d2f: Option<&Mat<f64>>,
) -> Result<StateSpace, SynthesisError> {
    p.partition(nmeas, ncon)?;
    let (n, m, pp) = (p.nstates(), p.ninputs(), p.noutputs());
    let nf = bf.ncols();
    let nz = pp - nmeas;
    let nw = m - ncon;
    let dim = |what, e: String, f: String| SynthesisError::Dimension {
        what,
        expected: e,
        found: f,
    };
    if bf.nrows() != n {
        return Err(dim(
            "Bf",
            format!("{n}x{nf}"),
            format!("{}x{}", bf.nrows(), nf),
        ));
    }
    check_finite(bf, "Bf")?;
    let zeros1 = Mat::zeros(nz, nf);
    let zeros2 = Mat::zeros(nmeas, nf);
    let d1 = d1f.unwrap_or(&zeros1);
    let d2 = d2f.unwrap_or(&zeros2);
    if d1.nrows() != nz || d1.ncols() != nf {
        return Err(dim(
            "D1f",
            format!("{nz}x{nf}"),
            format!("{}x{}", d1.nrows(), d1.ncols()),
        ));
    }
    if d2.nrows() != nmeas || d2.ncols() != nf {
        return Err(dim(
            "D2f",
            format!("{nmeas}x{nf}"),
            format!("{}x{}", d2.nrows(), d2.ncols()),
        ));
    }
    check_finite(d1, "D1f")?;
    check_finite(d2, "D2f")?;
    let col = |j: usize, old: &Mat<f64>, new: &dyn Fn(usize, usize) -> f64, i: usize| {
        if j < nw {
            old[(i, j)]
        } else if j < nw + nf {
            new(i, j - nw)
        } else {
            old[(i, j - nf)]
        }
    };
    let b = Mat::from_fn(n, m + nf, |i, j| col(j, &p.b, &|i, k| bf[(i, k)], i));
    let d = Mat::from_fn(pp, m + nf, |i, j| {
        col(
            j,
            &p.d,
            &|i, k| if i < nz { d1[(i, k)] } else { d2[(i - nz, k)] },
            i,
        )
    });
    let mut names: Vec<String> = p.input_names[..nw].to_vec();
    if nf == 1 {
        names.push("f".into());
    } else {
        names.extend((1..=nf).map(|k| format!("f{k}")));
    }
    names.extend(p.input_names[nw..].iter().cloned());
    let out = StateSpace::new(p.a.clone(), b, p.c.clone(), d)?
        .with_input_names(names)?
        .with_output_names(p.output_names.clone())?;
    Ok(out)
}
