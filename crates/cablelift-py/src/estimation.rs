//! `cablelift.estimation` and `cablelift.Camera`: the pose (18)–(20) and the tag geometry
//! (25)–(26).

use cablelift_core::estimation::{self, PoseMethod};
use cablelift_core::model::{Camera as CoreCamera, Lens};
use nalgebra::{Matrix3, Vector3};
use numpy::{PyArray1, PyArray2};
use pyo3::prelude::*;

use crate::args::{map_rows, rows_arg};
use crate::config::Config;
use crate::convert::{matrix3, Arg, Floats};
use crate::errors::{guard, input_error, IntoPyResult};

/// x_L (3,) and R_L (3, 3).
type Pose<'py> = (Bound<'py, PyArray1<f64>>, Bound<'py, PyArray2<f64>>);

/// (18)–(20) (`method="svd"`) or the Procrustes fit (`"kabsch"`): `(x_L (3,), R_L (3, 3))`.
#[pyfunction]
#[pyo3(signature = (points, rho, method = Arg("svd")), text_signature = "(points, rho, method='svd')")]
pub fn payload_pose<'py>(
    py: Python<'py>,
    points: Floats<'py>,
    rho: Floats<'py>,
    method: Arg<&str>,
) -> PyResult<Pose<'py>> {
    guard(py, || {
        let method = match method.0 {
            "svd" => PoseMethod::Svd,
            "kabsch" => PoseMethod::Kabsch,
            other => {
                return Err(input_error(
                    py,
                    format!("method must be \"svd\" or \"kabsch\", got {other:?}"),
                ))
            }
        };
        let (x, r) = estimation::payload_pose(
            &rows_arg(py, "points", &points, None)?,
            &rows_arg(py, "rho", &rho, None)?,
            method,
        )
        .py_err(py)?;
        Ok((
            PyArray1::from_slice(py, x.as_slice()),
            matrix3(py, r.matrix())?,
        ))
    })
}

/// A robot's tag camera: intrinsics (px), lens, and pose in the body frame.
#[pyclass(module = "cablelift", name = "Camera", frozen)]
pub struct Camera {
    pub camera: CoreCamera,
}

#[pymethods]
impl Camera {
    #[new]
    #[allow(non_snake_case, clippy::too_many_arguments)]
    #[pyo3(
        text_signature = "(fx, fy, cx, cy, *, lens='pinhole', distortion=None, R_body_camera=None, p_body_camera=None)"
    )]
    #[pyo3(signature = (fx, fy, cx, cy, *, lens = Arg("pinhole"), distortion = None, R_body_camera = None, p_body_camera = None))]
    fn new(
        py: Python<'_>,
        fx: Arg<f64>,
        fy: Arg<f64>,
        cx: Arg<f64>,
        cy: Arg<f64>,
        lens: Arg<&str>,
        distortion: Option<Arg<(f64, f64, f64, f64)>>,
        R_body_camera: Option<Floats<'_>>,
        p_body_camera: Option<Floats<'_>>,
    ) -> PyResult<Self> {
        let (fx, fy, cx, cy) = (fx.0, fy.0, cx.0, cy.0);
        let distortion = distortion.map(|d| d.0);
        guard(py, || {
            let lens = match lens.0 {
                "pinhole" => Lens::Pinhole,
                "fisheye" => Lens::Fisheye,
                other => {
                    return Err(input_error(
                        py,
                        format!("lens must be \"pinhole\" or \"fisheye\", got {other:?}"),
                    ))
                }
            };
            let rotation = match R_body_camera {
                None => Matrix3::identity(),
                Some(r) => {
                    let v = r.as_array();
                    if v.shape() != [3, 3] {
                        return Err(input_error(
                            py,
                            format!("R_body_camera has shape {:?}, expected (3, 3)", v.shape()),
                        ));
                    }
                    Matrix3::from_fn(|i, j| v[[i, j]])
                }
            };
            let rotation = cablelift_core::math::rotation_from_matrix(&rotation).py_err(py)?;
            let position = match p_body_camera {
                None => Vector3::zeros(),
                Some(p) => {
                    let v: Vec<f64> = p.as_array().iter().copied().collect();
                    if v.len() != 3 || !v.iter().all(|x| x.is_finite()) {
                        return Err(input_error(
                            py,
                            "p_body_camera must be 3 finite numbers (m)".into(),
                        ));
                    }
                    Vector3::new(v[0], v[1], v[2])
                }
            };
            let (k1, k2, k3, k4) = distortion.unwrap_or((0.0, 0.0, 0.0, 0.0));
            let camera = CoreCamera {
                lens,
                width: 0,
                height: 0,
                fx,
                fy,
                cx,
                cy,
                distortion: [k1, k2, k3, k4],
                rotation_body_camera: rotation,
                position_body_camera: position,
                frame_rate: 0.0,
                latency: 0.0,
                max_view_angle: std::f64::consts::FRAC_PI_2,
                exposure: 0.0,
                defocus: 0.0,
            };
            camera.check_geometry().py_err(py)?;
            Ok(Self { camera })
        })
    }

    /// Unit bearing in the camera frame of a pixel, (3,), or None beyond the lens's field.
    fn bearing<'py>(
        &self,
        py: Python<'py>,
        pixel: Arg<(f64, f64)>,
    ) -> PyResult<Option<Bound<'py, PyArray1<f64>>>> {
        let pixel = pixel.0;
        guard(py, || {
            if !(pixel.0.is_finite() && pixel.1.is_finite()) {
                return Err(input_error(
                    py,
                    format!("pixel must be finite, got {pixel:?}"),
                ));
            }
            Ok(estimation::tag::bearing(&self.camera, [pixel.0, pixel.1])
                .map(|b| PyArray1::from_slice(py, b.as_slice())))
        })
    }

    /// The pixels (…, 2) of points (…, 3) in the camera frame (m), through the lens wherever
    /// they fall (inside the image or not): a row is NaN for a point behind the camera
    /// (pinhole), at 90° or more from the optical axis (fisheye), or not finite. The on-board
    /// stack's own projection (`estimation::tag`), one point at a time.
    fn project<'py>(&self, py: Python<'py>, points: Floats<'py>) -> PyResult<Bound<'py, PyAny>> {
        guard(py, || {
            map_rows(py, "points", &points, |p: &[f64; 3]| {
                Ok(
                    estimation::tag::project_through_lens(&self.camera, &Vector3::from(*p))
                        .filter(|q| q.iter().all(|v| v.is_finite()))
                        .unwrap_or([f64::NAN; 2]),
                )
            })
        })
    }

    /// The unit bearings (…, 3) in the camera frame of pixels (…, 2): the inverse of
    /// `project`. A row is NaN for a pixel that is not finite, whose angle would reach 90°, or
    /// where the lens's distortion has no inverse.
    fn bearings<'py>(&self, py: Python<'py>, pixels: Floats<'py>) -> PyResult<Bound<'py, PyAny>> {
        guard(py, || {
            map_rows(py, "pixels", &pixels, |p: &[f64; 2]| {
                Ok(estimation::tag::bearing(&self.camera, *p).map_or([f64::NAN; 3], |b| b.into()))
            })
        })
    }

    /// Focal lengths and principal point, px.
    #[getter]
    fn fx(&self) -> f64 {
        self.camera.fx
    }

    #[getter]
    fn fy(&self) -> f64 {
        self.camera.fy
    }

    #[getter]
    fn cx(&self) -> f64 {
        self.camera.cx
    }

    #[getter]
    fn cy(&self) -> f64 {
        self.camera.cy
    }

    /// Fisheye coefficients k1…k4.
    #[getter]
    fn distortion(&self) -> (f64, f64, f64, f64) {
        let [a, b, c, d] = self.camera.distortion;
        (a, b, c, d)
    }

    /// Image size, px.
    #[getter]
    fn width(&self) -> u32 {
        self.camera.width
    }

    #[getter]
    fn height(&self) -> u32 {
        self.camera.height
    }

    /// Exposure time, s, and defocus blur σ, px, of the rendered images in `images` mode.
    #[getter]
    fn exposure(&self) -> f64 {
        self.camera.exposure
    }

    #[getter]
    fn defocus(&self) -> f64 {
        self.camera.defocus
    }

    #[getter]
    fn lens(&self) -> &'static str {
        match self.camera.lens {
            Lens::Pinhole => "pinhole",
            Lens::Fisheye => "fisheye",
        }
    }

    #[getter]
    #[allow(non_snake_case)]
    fn R_body_camera<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        guard(py, || {
            matrix3(py, self.camera.rotation_body_camera.matrix())
        })
    }

    #[getter]
    fn p_body_camera<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_slice(py, self.camera.position_body_camera.as_slice())
    }

    fn __repr__(&self) -> String {
        let c = &self.camera;
        format!(
            "Camera(fx={}, fy={}, cx={}, cy={}, lens={:?})",
            c.fx,
            c.fy,
            c.cx,
            c.cy,
            self.lens()
        )
    }
}

/// Robot k's camera, as the scenario gives it.
pub fn camera_of(config: &Config, k: usize) -> Option<Camera> {
    config.scenario.team.robots.get(k).map(|r| Camera {
        camera: r.camera.clone(),
    })
}

/// (25)–(26): the attach point in the body frame (3,), or None for an invalid detection.
#[pyfunction]
#[pyo3(
    signature = (pixel, camera, cable_length, *, range = None, range_gate = Arg(0.2)),
    text_signature = "(pixel, camera, cable_length, *, range=None, range_gate=0.2)"
)]
pub fn attach_point_from_pixel<'py>(
    py: Python<'py>,
    pixel: Arg<(f64, f64)>,
    camera: Arg<Bound<'py, Camera>>,
    cable_length: Arg<f64>,
    range: Option<Arg<f64>>,
    range_gate: Arg<f64>,
) -> PyResult<Option<Bound<'py, PyArray1<f64>>>> {
    let (pixel, cable_length, range_gate) = (pixel.0, cable_length.0, range_gate.0);
    let range = range.map(|r| r.0);
    guard(py, || {
        if !(pixel.0.is_finite() && pixel.1.is_finite()) {
            return Err(input_error(
                py,
                format!("pixel must be finite, got {pixel:?}"),
            ));
        }
        if !(cable_length.is_finite() && cable_length > 0.0) {
            return Err(input_error(
                py,
                format!("cable_length must be positive, got {cable_length}"),
            ));
        }
        if !(range_gate.is_finite() && range_gate > 0.0) {
            return Err(input_error(
                py,
                format!("range_gate must be positive, got {range_gate}"),
            ));
        }
        let camera = &camera.get().camera;
        let pixel = [pixel.0, pixel.1];
        if let Some(range) = range {
            if !range.is_finite() {
                return Err(input_error(
                    py,
                    format!("range must be finite, got {range}"),
                ));
            }
            if !estimation::passes_range_gate(camera, pixel, range, cable_length, range_gate) {
                return Ok(None);
            }
        }
        Ok(
            estimation::attach_point_from_pixel(camera, pixel, cable_length)
                .map(|p| PyArray1::from_slice(py, p.as_slice())),
        )
    })
}

/// The value below which a χ² variable of `dof` degrees of freedom falls with probability `p`
/// (the inverse of its distribution function), as the filters' gates and the consistency
/// bands use it.
#[pyfunction]
pub fn chi_square_quantile(py: Python<'_>, dof: Arg<usize>, p: Arg<f64>) -> PyResult<f64> {
    let (dof, p) = (dof.0, p.0);
    guard(py, || {
        if dof == 0 || !(p > 0.0 && p < 1.0) {
            return Err(input_error(
                py,
                format!("needs dof ≥ 1 and a probability in (0, 1), got dof = {dof}, p = {p}"),
            ));
        }
        Ok(estimation::chi_square_quantile(dof, p))
    })
}
