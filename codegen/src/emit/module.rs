//! One model's module: constants, parameters, the paper's functions and the runtime trait.

use proc_macro2::TokenStream;
use quote::quote;

use super::function::{emit, usize_lit, Arg, Emitted, Function, Value};
use super::printer::ident;
use crate::derive::Objects;
use crate::model::Robot;
use crate::Trig;

/// The functions of a model, in the order they appear in the generated module.
pub fn functions(robot: &Robot, o: &Objects) -> Vec<Function> {
    let d = robot.dims();
    let names = |v: &mut dyn Iterator<Item = &str>| v.collect::<Vec<_>>().join(", ");
    let task = names(&mut robot.task.iter().map(|t| t.name.as_str()));
    let steering = names(&mut robot.steering.iter().map(|t| t.name.as_str()));
    let config = names(&mut robot.configuration().map(|t| t.name.as_str()));
    let (nm, np, nphi) = (d.nm, d.np, d.nphi);
    let grad = |range: std::ops::Range<usize>| Value::Vector(o.fused_h.1[range].to_vec());
    let grad_bounded = |range: std::ops::Range<usize>| Value::Vector(o.fused_h_bounded.1[range].to_vec());
    let (q, um, up) = (Arg::Q, Arg::ArmInputs, Arg::DriveInputs);
    let (uphi, updot, psi) = (Arg::SteeringInputs, Arg::DriveRates, Arg::Castors);
    let task_value = || match &o.pose {
        Some(pose) => Value::Pose(pose.clone()),
        None => Value::Vector(o.f.clone()),
    };
    let velocity_fields =
        || vec![("f", task_value()), ("jm", Value::Matrix(o.jm.clone())), ("jpgp", Value::Matrix(o.jpgp.clone()))];
    let mut gradient_fields = velocity_fields();
    gradient_fields.extend([
        ("gp", Value::Matrix(o.gp.clone())),
        ("h", Value::Scalar(o.fused_h.0)),
        ("grad_m", grad(0..nm)),
        ("grad_p", grad(nm..nm + np)),
        ("grad_phi", grad(nm + np..nm + np + nphi)),
    ]);
    let mut bounded_fields = velocity_fields();
    bounded_fields.extend([
        ("gp", Value::Matrix(o.gp.clone())),
        ("h", Value::Scalar(o.fused_h_bounded.0)),
        ("grad_m", grad_bounded(0..nm)),
        ("grad_p", grad_bounded(nm..nm + np)),
        ("grad_phi", grad_bounded(nm + np..nm + np + nphi)),
    ]);
    let mut acceleration_fields = velocity_fields();
    acceleration_fields.extend([("a_phi", Value::Matrix(o.a_phi.clone())), ("b", Value::Vector(o.b.clone()))]);
    let f = |name, doc: String, args, ret, value| Function { name, doc, args, ret, value };
    let mut out = vec![
        f(
            "f",
            match &robot.orientation {
                Some(_) => format!(
                    "Task map t = f(q_m, p) of eq. (3): ({task}), {}×1: the end effector's position and the rotation vector r of its rotation R = exp(\\[r\\]×) (|r| ≤ π; `nmm_runtime::so3::pose`).",
                    d.nt
                ),
                None => format!("Task map t = f(q_m, p) of eq. (3): ({task}), {}×1.", d.nt),
            },
            vec![q],
            quote!(::nmm_runtime::nalgebra::SVector<T, NT>),
            task_value(),
        ),
        f(
            "jm",
            match &robot.orientation {
                Some(_) => format!(
                    "Arm Jacobian J_m, {}×{}: ṫ = J_m u_m with ṫ = (ṗ, ω), ω the end effector's angular velocity in world axes (the geometric Jacobian; its angular columns are the joints' world axes).",
                    d.nt, d.nm
                ),
                None => format!("Arm Jacobian J_m = ∂f/∂q_m, {}×{}.", d.nt, d.nm),
            },
            vec![q],
            quote!(::nmm_runtime::nalgebra::SMatrix<T, NT, NM>),
            Value::Matrix(o.jm.clone()),
        ),
        f(
            "jp",
            match &robot.orientation {
                Some(_) => format!("Base Jacobian J_p, {}×{}: (ṗ, ω) per unit rate of each pose variable.", d.nt, d.np),
                None => format!("Base Jacobian J_p = ∂f/∂p, {}×{}.", d.nt, d.np),
            },
            vec![q],
            quote!(::nmm_runtime::nalgebra::SMatrix<T, NT, NP>),
            Value::Matrix(o.jp.clone()),
        ),
        f(
            "gp",
            format!("G_p(q_b) of eq. (2), {}×{}: ṗ = G_p u_p; column i is g_(p,i).", d.np, d.mp),
            vec![q],
            quote!(::nmm_runtime::nalgebra::SMatrix<T, NP, MP>),
            Value::Matrix(o.gp.clone()),
        ),
        f(
            "jbar",
            format!("J̄ = (J_m  J_p G_p) of eq. (4), {}×{}: ṫ = J̄ (u_m, u_p).", d.nt, d.nbar()),
            vec![q],
            quote!(::nmm_runtime::nalgebra::SMatrix<T, NT, NBAR>),
            Value::Matrix(o.jbar.clone()),
        ),
        f(
            "dgp_dphi",
            format!("∂G_p/∂φ_j for each steering angle φ_j ({steering}), {} matrices of {}×{}.", d.nphi, d.np, d.mp),
            vec![q],
            quote!([::nmm_runtime::nalgebra::SMatrix<T, NP, MP>; NPHI]),
            Value::Array(o.dgp_dphi.iter().cloned().map(Value::Matrix).collect()),
        ),
        f(
            "a",
            format!("Decoupling matrix A(q, u_p) of eq. (9), {}×{}: ẗ = A (u̇_m, u̇_p, u_φ) + b.", d.nt, d.nu()),
            vec![q, up],
            quote!(::nmm_runtime::nalgebra::SMatrix<T, NT, NU>),
            Value::Matrix(o.a.clone()),
        ),
        f(
            "b",
            format!("Drift b(q, u_m, u_p) of eq. (9), {}×1.", d.nt),
            vec![q, um, up],
            quote!(::nmm_runtime::nalgebra::SVector<T, NT>),
            Value::Vector(o.b.clone()),
        ),
        f("h", "Manipulability H = sqrt(det J̄ J̄ᵀ), a scalar.".to_string(), vec![q], quote!(T), Value::Scalar(o.h)),
        f(
            "grad_h",
            format!("Gradient ∇_q H over ({config}), {}×1.", d.nq),
            vec![q],
            quote!(::nmm_runtime::nalgebra::SVector<T, NQ>),
            Value::Vector(o.grad_h.clone()),
        ),
        f(
            "h_bounded",
            "Bounded manipulability H̃ = sqrt(det J̃ J̃ᵀ), J̃ = (J_m  J_p G̃_p) with the columns of G_p scaled to unit length: finite where G_p has a pole; a scalar.".to_string(),
            vec![q],
            quote!(T),
            Value::Scalar(o.h_bounded),
        ),
        f(
            "grad_h_bounded",
            format!("Gradient ∇_q H̃ of the bounded manipulability over ({config}), {}×1.", d.nq),
            vec![q],
            quote!(::nmm_runtime::nalgebra::SVector<T, NQ>),
            Value::Vector(o.grad_h_bounded.clone()),
        ),
        f(
            "sketch",
            "Drawing geometry in the world plane: body (x, y, heading, length) if the base has one, each wheel's centre and heading (x, y, ψ), then the arm's joints and end effector (x, y), then their heights z for a spatial arm.".to_string(),
            vec![q],
            quote!(::nmm_runtime::nalgebra::SVector<T, NSKETCH>),
            Value::Vector(robot.sketch.flatten()),
        ),
        f(
            "wheel_angles",
            "Orientation of each wheel of the base w.r.t. the body axis, NWHEELS×1: the steering angles themselves, and those of the dependent wheels that keep every wheel rolling without slip (a wheel that follows the commanded motion points along its centre's velocity under u_p).".to_string(),
            vec![q, up],
            quote!(::nmm_runtime::nalgebra::SVector<T, NWHEELS>),
            Value::Vector(o.wheel_angles.clone()),
        ),
        f(
            "wheel_speeds",
            "Rolling speed of each wheel's centre along its orientation under u_p, NWHEELS×1: what each drive motor must do.".to_string(),
            vec![q, up],
            quote!(::nmm_runtime::nalgebra::SVector<T, NWHEELS>),
            Value::Vector(o.wheel_speeds.clone()),
        ),
        f(
            "steering_rates",
            "Steering rate β̇ of each wheel, NWHEELS×1 (rad/s): u_φ for an independently steered wheel, the rate that keeps a coordinated wheel's axle through the instantaneous centre of rotation, the rate of a wheel that follows the motion (it reads u_p and u̇_p), 0 for fixed and Swedish wheels.".to_string(),
            vec![q, up, uphi, updot],
            quote!(::nmm_runtime::nalgebra::SVector<T, NWHEELS>),
            Value::Vector(o.steering_rates.clone()),
        ),
        f(
            "castor_rates",
            "Swivel rate ψ̇ of each castor w.r.t. the body, NCASTORS×1 (rad/s): ψ̇ = c(A, ψ)·t / d − ω for the body twist t = Σ u_p (castor axis A, offset d), what keeps its contact point rolling without side slip.".to_string(),
            vec![q, psi, up],
            quote!(::nmm_runtime::nalgebra::SVector<T, NCASTORS>),
            Value::Vector(o.castor_rates.clone()),
        ),
        f(
            "castor_speeds",
            "Rim speed of each castor, NCASTORS×1 (m/s): j(A, ψ)·t, positive when it rolls towards its axis.".to_string(),
            vec![q, psi, up],
            quote!(::nmm_runtime::nalgebra::SVector<T, NCASTORS>),
            Value::Vector(o.castor_speeds.clone()),
        ),
        f(
            "base_singularity",
            "The base's distance from a pole of G_p, a scalar in [-1, 1]: Δ / (|k1 × k2| |L|) with Δ = det [K; L] of the defining no-slip rows K and the drive inputs' rows L (δm = 1; Δ / (|k1| |L1| |L2|) for δm = 2, Δ / (|L1| |L2| |L3|) for δm = 3). 0 where the drive inputs stop determining the motion; its sign changes across a pole. 1 for a custom base.".to_string(),
            vec![q],
            quote!(T),
            Value::Scalar(o.base_singularity),
        ),
        f(
            "velocity_terms",
            "Fused: f, J_m and J_p G_p in one pass, for law (5).".to_string(),
            vec![q],
            quote!(VelocityTerms<T>),
            Value::Struct("VelocityTerms", velocity_fields()),
        ),
        f(
            "gradient_terms",
            "Fused: f, J_m, J_p G_p, G_p, H and ∇_q H (split as q_m, p, φ) in one pass, for law (8).".to_string(),
            vec![q],
            quote!(GradientTerms<T>),
            Value::Struct("GradientTerms", gradient_fields),
        ),
        f(
            "bounded_gradient_terms",
            "Fused: f, J_m, J_p G_p, G_p, H̃ and ∇_q H̃ (the bounded manipulability, split as q_m, p, φ) in one pass, for law (8) with the bounded measure.".to_string(),
            vec![q],
            quote!(GradientTerms<T>),
            Value::Struct("GradientTerms", bounded_fields),
        ),
        f(
            "acceleration_terms",
            "Fused: f, J_m, J_p G_p, the steering block of A and b in one pass, for law (10).".to_string(),
            vec![q, um, up],
            quote!(AccelerationTerms<T>),
            Value::Struct("AccelerationTerms", acceleration_fields),
        ),
    ];
    let at = out.iter().position(|f| f.name == "wheel_speeds").map_or(out.len(), |i| i + 1);
    out.splice(at..at, rate_functions(o));
    let at = out.iter().position(|f| f.name == "base_singularity").map_or(out.len(), |i| i + 1);
    out.insert(at, wheel_commands(o));
    out
}

/// Every motor's command in one pass (`nmm_runtime::WheelCommands`).
fn wheel_commands(o: &Objects) -> Function {
    let rates = match &o.wheel_rates {
        Some(r) => Value::Some(Box::new(Value::Vector(r.clone()))),
        None => Value::None,
    };
    Function {
        name: "wheel_commands",
        doc: "Fused: every motor's command at one instant in one pass: each wheel's angle, rim speed, rotation rate (where the model gives the radii) and steering rate, each castor's swivel rate and rim speed, and the base's distance from a pole. u̇_p is read by wheels that follow the motion only; ψ are the castors' angles.".to_string(),
        args: vec![Arg::Q, Arg::DriveInputs, Arg::SteeringInputs, Arg::DriveRates, Arg::Castors],
        ret: quote!(WheelCommands<T>),
        value: Value::Struct(
            "WheelCommands",
            vec![
                ("angles", Value::Vector(o.wheel_angles.clone())),
                ("speeds", Value::Vector(o.wheel_speeds.clone())),
                ("rates", rates),
                ("steering_rates", Value::Vector(o.steering_rates.clone())),
                ("castor_rates", Value::Vector(o.castor_rates.clone())),
                ("castor_speeds", Value::Vector(o.castor_speeds.clone())),
                ("singularity", Value::Scalar(o.base_singularity)),
            ],
        ),
    }
}

/// The optional wheel function: `wheel_rates` where the model gives every wheel's radius.
fn rate_functions(o: &Objects) -> Vec<Function> {
    let mut out = Vec::new();
    if let Some(rates) = &o.wheel_rates {
        out.push(Function {
            name: "wheel_rates",
            doc: "Rotation rate of each wheel, NWHEELS×1 (rad/s): its rim speed over its radius, what each drive motor turns at (before its gear ratio).".to_string(),
            args: vec![Arg::Q, Arg::DriveInputs],
            ret: quote!(::nmm_runtime::nalgebra::SVector<T, NWHEELS>),
            value: Value::Vector(rates.clone()),
        });
    }
    out
}

/// `f64` literal code for a limit, ±∞ where it is absent.
fn bound(v: Option<f64>, negative: bool) -> TokenStream {
    match v {
        Some(x) => {
            let lit = proc_macro2::Literal::f64_unsuffixed(x.abs());
            if x < 0.0 {
                quote!(-#lit)
            } else {
                quote!(#lit)
            }
        }
        None if negative => quote!(f64::NEG_INFINITY),
        None => quote!(f64::INFINITY),
    }
}

/// The body of the generated `limits()`: the model file's limits, ±∞ where absent.
fn limits_value(robot: &Robot) -> TokenStream {
    use crate::model::limits::VarLimits;
    let l = &robot.limits;
    let vector = |items: &[VarLimits], len: TokenStream, pick: &dyn Fn(&VarLimits) -> TokenStream| {
        let entries: Vec<TokenStream> = items
            .iter()
            .map(|v| {
                let b = pick(v);
                quote!(::nmm_runtime::nalgebra::convert::<f64, T>(#b))
            })
            .collect();
        quote!(::nmm_runtime::nalgebra::SVector::<T, #len>::from([#(#entries),*]))
    };
    let (nm, mp, nphi) = (quote!(NM), quote!(MP), quote!(NPHI));
    let fields = [
        ("arm_min", vector(&l.arm, nm.clone(), &|v| bound(v.min, true))),
        ("arm_max", vector(&l.arm, nm.clone(), &|v| bound(v.max, false))),
        ("arm_velocity", vector(&l.arm, nm.clone(), &|v| bound(v.velocity, false))),
        ("arm_acceleration", vector(&l.arm, nm, &|v| bound(v.acceleration, false))),
        ("drive_velocity", vector(&l.drive, mp.clone(), &|v| bound(v.velocity, false))),
        ("drive_acceleration", vector(&l.drive, mp, &|v| bound(v.acceleration, false))),
        ("steering_min", vector(&l.steering, nphi.clone(), &|v| bound(v.min, true))),
        ("steering_max", vector(&l.steering, nphi.clone(), &|v| bound(v.max, false))),
        ("steering_rate", vector(&l.steering, nphi, &|v| bound(v.velocity, false))),
    ];
    let fields = fields.iter().map(|(n, v)| {
        let n = ident(n);
        quote!(#n: #v)
    });
    quote!(::nmm_runtime::Limits { #(#fields),* })
}

/// Doc lines of `limits()`: a table of the model file's limits.
fn limits_doc(robot: &Robot) -> Vec<String> {
    let fmt = |v: Option<f64>| v.map_or("—".to_string(), |x| format!("{x}"));
    let range = |v: &crate::model::limits::VarLimits| match (v.min, v.max) {
        (Some(a), Some(b)) => format!("[{a}, {b}]"),
        _ => "—".to_string(),
    };
    let mut out = vec![
        " The model file's limits (SI units; — is unlimited), the default of [`Model::limits`].".to_string(),
        String::new(),
        " | variable | range | speed | acceleration |".to_string(),
        " |---|---|---|---|".to_string(),
    ];
    let l = &robot.limits;
    for (v, lim) in robot.arm.iter().zip(&l.arm) {
        out.push(format!(" | {} | {} | {} | {} |", v.name, range(lim), fmt(lim.velocity), fmt(lim.acceleration)));
    }
    for (v, lim) in robot.drive_inputs.iter().zip(&l.drive) {
        out.push(format!(" | {} | — | {} | {} |", v.name, fmt(lim.velocity), fmt(lim.acceleration)));
    }
    for (v, lim) in robot.steering.iter().zip(&l.steering) {
        out.push(format!(" | {} | {} | {} | — |", v.name, range(lim), fmt(lim.velocity)));
    }
    if !l.wheels.is_empty() {
        out.push(String::new());
        out.push(" The wheels' limits, as the bounds above hold them:".to_string());
        out.push(String::new());
        out.extend(l.wheels.iter().map(|w| format!(" - {w}")));
    }
    out
}

/// Generated module of one model, and the operation count of each function.
pub struct ModuleCode {
    /// The module, unformatted.
    pub tokens: TokenStream,
    /// Every function of the module, in order.
    pub functions: Vec<Emitted>,
}

fn str_array(items: impl Iterator<Item = String>) -> TokenStream {
    let items: Vec<String> = items.collect();
    quote! { [#(#items),*] }
}

/// Emits the whole module of `robot`, whose code reaches the runtime crate through `runtime`.
pub fn module(robot: &Robot, objects: &Objects, trig: Trig, runtime: &str) -> ModuleCode {
    let d = robot.dims();
    let param_names: Vec<String> = robot.params.iter().map(|p| p.name.clone()).collect();
    let lens = [d.nq, d.nm, d.mp, d.nphi, robot.castors.len()];
    let emitted: Vec<Emitted> =
        functions(robot, objects).iter().map(|f| emit(&robot.graph, f, lens, &param_names, trig, runtime)).collect();
    let bodies = emitted.iter().map(|e| &e.tokens);

    let name = ident(&robot.name);
    let name_str = &robot.name;
    let [nq, nm, np, nphi, mp, nt, nbar, nu] = [d.nq, d.nm, d.np, d.nphi, d.mp, d.nt, d.nbar(), d.nu()].map(usize_lit);
    let sketch_body = robot.sketch.body.is_some();
    let nwheels = usize_lit(robot.wheels.len());
    let wheel_names = str_array(robot.wheels.iter().map(|w| w.name.clone()));
    let wheel_kinds = str_array(robot.wheels.iter().map(|w| w.kind.name().to_string()));
    let gammas = robot.wheels.iter().map(|w| {
        let g = if let crate::model::WheelKind::Swedish(g) = w.kind { g } else { 0.0 };
        proc_macro2::Literal::f64_unsuffixed(g)
    });
    let ncastors = usize_lit(robot.castors.len());
    let castor_names = str_array(robot.castors.iter().map(|c| c.name.clone()));
    let castor_angles = str_array(robot.castors.iter().map(|c| c.angle.name.clone()));
    let castor_geometry = robot.castors.iter().map(|c| {
        let [x, y, d] = c.geometry.map(proc_macro2::Literal::f64_unsuffixed);
        quote!([#x, #y, #d])
    });
    let (delta_m, delta_s) = robot.base_class.unwrap_or((d.mp, d.nphi));
    let [delta_m, delta_s] = [delta_m, delta_s].map(usize_lit);
    let has_rates = objects.wheel_rates.is_some();
    let wheel_list = robot.base_expansion.clone().unwrap_or_default();
    let [sketch_wheels, sketch_links, nsketch] =
        [robot.sketch.wheels.len(), robot.sketch.links.len(), robot.sketch.flatten().len()].map(usize_lit);
    let config = str_array(robot.configuration().map(|v| v.name.clone()));
    let inputs = str_array(robot.inputs().map(|v| v.name.clone()));
    let config_units = str_array(robot.config_units.iter().map(|u| u.to_string()));
    let input_units = str_array(robot.input_units.iter().map(|u| u.to_string()));
    let task_units = str_array(robot.task_units.iter().map(|u| u.to_string()));
    let task = str_array(robot.task.iter().map(|v| v.name.clone()));
    let rotation = match &robot.orientation {
        Some(o) => {
            let row = usize_lit(o.row);
            quote!(Some(#row))
        }
        None => quote!(None),
    };
    let angles = proc_macro2::Literal::u64_unsuffixed(robot.angle_mask());
    let nparams = usize_lit(robot.params.len());
    let param_pairs: Vec<TokenStream> = robot
        .params
        .iter()
        .map(|p| {
            let (n, v) = (&p.name, proc_macro2::Literal::f64_unsuffixed(p.value));
            quote! { (#n, #v) }
        })
        .collect();
    let params_doc = format!(" Parameters of `{}` (SI units); `Default` gives the model file's values.", robot.name);
    let fields: Vec<TokenStream> = robot
        .params
        .iter()
        .map(|p| {
            let n = ident(&p.name);
            let doc = format!(" `{}` = {} in the model file.", p.name, p.value);
            quote! { #[doc = #doc] pub #n: T }
        })
        .collect();
    let defaults: Vec<TokenStream> = robot
        .params
        .iter()
        .map(|p| {
            let n = ident(&p.name);
            let v = proc_macro2::Literal::f64_unsuffixed(p.value);
            quote! { #n: ::nmm_runtime::nalgebra::convert(#v) }
        })
        .collect();
    let (marker_field, marker_default) = if robot.params.is_empty() {
        (quote! { _scalar: ::core::marker::PhantomData<T> }, quote! { _scalar: ::core::marker::PhantomData })
    } else {
        (quote!(), quote!())
    };
    let description = format!(" {}", if robot.description.is_empty() { &robot.name } else { &robot.description });
    let layout = format!(
        " Configuration q = ({}); inputs u = ({}); task t = ({}). Base `{}`, arm `{}`, task `{}`; generated from `{}`.",
        robot.configuration().map(|v| v.name.as_str()).collect::<Vec<_>>().join(", "),
        robot.inputs().map(|v| v.name.as_str()).collect::<Vec<_>>().join(", "),
        robot.task.iter().map(|v| v.name.as_str()).collect::<Vec<_>>().join(", "),
        robot.base_kind,
        robot.arm_kind,
        robot.task_kind,
        robot.file,
    );
    let model_doc =
        format!(" `{}` with its parameters and limits; implements [`nmm_runtime::Kinematics`].", robot.name);
    let limits_body = limits_value(robot);
    let limits_doc = limits_doc(robot);
    let rt = quote!(::nmm_runtime);
    let na = quote!(::nmm_runtime::nalgebra);

    let tokens = quote! {
        #[doc = #description]
        #[doc = ""]
        #[doc = #layout]
        #[deny(warnings, missing_docs)]
        #[allow(clippy::approx_constant, clippy::excessive_precision, clippy::too_many_arguments, clippy::many_single_char_names, clippy::module_inception, clippy::let_and_return)]
        pub mod #name {
            /// Model name.
            pub const NAME: &str = #name_str;
            /// ν_q, configuration variables.
            pub const NQ: usize = #nq;
            /// μ_m = ν_m, arm joints.
            pub const NM: usize = #nm;
            /// ν_p, base pose variables.
            pub const NP: usize = #np;
            /// μ_φ = ν_φ, steering angles.
            pub const NPHI: usize = #nphi;
            /// μ_p, driving inputs.
            pub const MP: usize = #mp;
            /// σ_t, task coordinates.
            pub const NT: usize = #nt;
            /// μ_m + μ_p, columns of J̄.
            pub const NBAR: usize = #nbar;
            /// μ_u = μ_m + μ_p + μ_φ, inputs.
            pub const NU: usize = #nu;
            /// Whether [`sketch`] starts with the body frame and length.
            pub const SKETCH_BODY: bool = #sketch_body;
            /// Wheels in [`sketch`].
            pub const SKETCH_WHEELS: usize = #sketch_wheels;
            /// Arm points in [`sketch`] (their heights follow for a spatial arm).
            pub const SKETCH_LINK_POINTS: usize = #sketch_links;
            /// Length of [`sketch`]'s output.
            pub const NSKETCH: usize = #nsketch;
            /// Built wheels in [`wheel_angles`], [`wheel_speeds`] and [`steering_rates`] (0 for custom bases).
            pub const NWHEELS: usize = #nwheels;
            /// Names of the built wheels, in the order of the wheel functions.
            pub const WHEELS: [&str; NWHEELS] = #wheel_names;
            /// Each wheel's type: `fixed`, `independent`, `coordinated`, `follows_motion` or `swedish`.
            pub const WHEEL_KINDS: [&str; NWHEELS] = #wheel_kinds;
            /// Each wheel's roller angle γ (rad): a Swedish wheel rolls along β + γ at cos γ of its rim speed; 0 for conventional wheels.
            pub const WHEEL_GAMMA: [f64; NWHEELS] = [#(#gammas),*];
            /// Castors (passive off-centred wheels) in [`castor_rates`] and [`castor_speeds`].
            pub const NCASTORS: usize = #ncastors;
            /// Names of the castors.
            pub const CASTORS: [&str; NCASTORS] = #castor_names;
            /// Names of the castors' swivel angles ψ, states outside q (the simulator integrates them).
            pub const CASTOR_ANGLES: [&str; NCASTORS] = #castor_angles;
            /// Each castor's steering axis (x, y) and offset d in the body frame at the model file's values (m).
            pub const CASTOR_GEOMETRY: [[f64; 3]; NCASTORS] = [#(#castor_geometry),*];
            /// δm, the base's degree of mobility (Campion; μ_p for a custom base).
            pub const DELTA_M: usize = #delta_m;
            /// δs, the base's degree of steerability (Campion; μ_φ for a custom base).
            pub const DELTA_S: usize = #delta_s;
            /// Whether the model gives every wheel's radius, so that [`wheel_commands`] has the rotation rates.
            pub const HAS_WHEEL_RATES: bool = #has_rates;
            /// A `wheels` base's wheel list and drive inputs as JSON (a preset expanded); empty for the other kinds.
            pub const WHEEL_LIST: &str = #wheel_list;
            /// Every motor's command, at this model's sizes.
            pub type WheelCommands<T> = #rt::WheelCommands<T, NWHEELS, NCASTORS>;
            /// Names of q in order: arm joints, pose, steering.
            pub const CONFIGURATION: [&str; NQ] = #config;
            /// Names of u in order: arm joint velocities, driving, steering velocities.
            pub const INPUTS: [&str; NU] = #inputs;
            /// Units of q (`m`, `rad`; empty where the model does not say).
            pub const CONFIGURATION_UNITS: [&str; NQ] = #config_units;
            /// Units of u (`m/s`, `rad/s`; empty where the model does not say).
            pub const INPUT_UNITS: [&str; NU] = #input_units;
            /// Units of the task coordinates (`m`, `rad`; empty for a custom task).
            pub const TASK_UNITS: [&str; NT] = #task_units;
            /// Names of the task coordinates.
            pub const TASK: [&str; NT] = #task;
            /// For a geometric pose task, the first of the three rows holding the rotation
            /// vector in t (and ω in ṫ); `None` otherwise.
            pub const ROTATION: Option<usize> = #rotation;
            /// The task coordinates that are angles read off atan2 (bit i for coordinate i): their errors are taken the short way, in (−π, π].
            pub const ANGLES: u64 = #angles;
            /// The model's sizes as nalgebra dimensions, for the runtime's generic types.
            pub type Shape = #rt::Shape<#na::Const<NQ>, #na::Const<NT>, #na::Const<NM>, #na::Const<NP>, #na::Const<NPHI>, #na::Const<MP>>;
            /// What law (5) needs, at this model's sizes.
            pub type VelocityTerms<T> = #rt::VelocityTerms<T, #na::Const<NT>, #na::Const<NM>, #na::Const<MP>>;
            /// What law (8) needs, at this model's sizes.
            pub type GradientTerms<T> = #rt::GradientTerms<T, #na::Const<NT>, #na::Const<NM>, #na::Const<NP>, #na::Const<NPHI>, #na::Const<MP>>;
            /// What law (10) needs, at this model's sizes.
            pub type AccelerationTerms<T> = #rt::AccelerationTerms<T, #na::Const<NT>, #na::Const<NM>, #na::Const<NPHI>, #na::Const<MP>>;
            /// The robot's limits, at this model's sizes.
            pub type Limits<T> = #rt::Limits<T, #na::Const<NM>, #na::Const<MP>, #na::Const<NPHI>>;
            /// Parameter names and the model file's values.
            pub const PARAMS: [(&str, f64); #nparams] = [#(#param_pairs),*];

            #[doc = #params_doc]
            #[derive(Clone, Copy, Debug, PartialEq)]
            pub struct Params<T> {
                #(#fields,)*
                #marker_field
            }

            impl<T: #na::RealField + Copy> Default for Params<T> {
                fn default() -> Self {
                    Params { #(#defaults,)* #marker_default }
                }
            }

            #(#[doc = #limits_doc])*
            pub fn limits<T: #na::RealField + Copy>() -> Limits<T> {
                #limits_body
            }

            #[doc = #model_doc]
            #[derive(Clone, Copy, Debug, PartialEq)]
            pub struct Model<T: #na::RealField + Copy> {
                /// The parameter values the model is evaluated with.
                pub params: Params<T>,
                /// The ranges and bounds the limited laws and a limited simulation respect.
                pub limits: Limits<T>,
            }

            impl<T: #na::RealField + Copy> Default for Model<T> {
                fn default() -> Self {
                    Model { params: Params::default(), limits: limits() }
                }
            }

            #(#bodies)*


            impl<T: #na::RealField + Copy> #rt::Kinematics<T, #na::Const<NQ>, #na::Const<NT>, #na::Const<NM>, #na::Const<NP>, #na::Const<NPHI>, #na::Const<MP>> for Model<T> {
                const NAME: &'static str = NAME;
                const CONFIGURATION: &'static [&'static str] = &CONFIGURATION;
                const TASK: &'static [&'static str] = &TASK;
                const ROTATION: Option<usize> = ROTATION;
                const ANGLES: u64 = ANGLES;
                fn shape(&self) -> Shape {
                    Shape::FIXED
                }
                fn task(&self, q: &#na::SVector<T, NQ>) -> #na::SVector<T, NT> {
                    f(q, &self.params)
                }
                fn gp(&self, q: &#na::SVector<T, NQ>) -> #na::SMatrix<T, NP, MP> {
                    gp(q, &self.params)
                }
                fn h(&self, q: &#na::SVector<T, NQ>) -> T {
                    h(q, &self.params)
                }
                fn limits(&self) -> Limits<T> {
                    self.limits
                }
                #[inline(always)]
                fn velocity_terms(&self, q: &#na::SVector<T, NQ>) -> VelocityTerms<T> {
                    velocity_terms(q, &self.params)
                }
                #[inline(always)]
                fn gradient_terms(&self, q: &#na::SVector<T, NQ>) -> GradientTerms<T> {
                    gradient_terms(q, &self.params)
                }
                #[inline(always)]
                fn bounded_gradient_terms(&self, q: &#na::SVector<T, NQ>) -> GradientTerms<T> {
                    bounded_gradient_terms(q, &self.params)
                }
                #[inline(always)]
                fn acceleration_terms(
                    &self,
                    q: &#na::SVector<T, NQ>,
                    u_m: &#na::SVector<T, NM>,
                    u_p: &#na::SVector<T, MP>,
                ) -> AccelerationTerms<T> {
                    acceleration_terms(q, u_m, u_p, &self.params)
                }
            }
        }
    };
    ModuleCode { tokens, functions: emitted }
}
