//! CPU-only: every `.wgsl` under `shaders/` parses and validates with naga (includes resolved
//! from disk), every Rust twin of a WGSL struct has the same size and field offsets, every struct
//! bound as a uniform or storage buffer has a twin, and every kernel's host WORKGROUP_SIZE equals
//! its shader's `@workgroup_size`.

use std::collections::HashMap;
use std::path::{Path, PathBuf};

use lift::envs::joystick::JoystickKernels;
use lift::gpu::layout::StructLayout;
use lift::gpu::shader::compose_with;
use lift::sim::codegen::WmPass;
use lift::sim::kernels::StepPhysics;
use lift::wm::gpu::WmGpu;

fn shader_root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("shaders")
}

fn wgsl_files(dir: &Path, out: &mut Vec<PathBuf>) {
    for e in std::fs::read_dir(dir).unwrap().flatten() {
        let p = e.path();
        if p.is_dir() {
            wgsl_files(&p, out);
        } else if p.extension().is_some_and(|x| x == "wgsl") {
            out.push(p);
        }
    }
}

fn rel(p: &Path) -> String {
    p.strip_prefix(shader_root()).unwrap().to_string_lossy().replace('\\', "/")
}

/// The step kernel's body is generated per model at pipeline creation; here it is generated for
/// t1_12dof (the sizes in sim/model_sizes.wgsl).
fn generated_step() -> String {
    let model = lift::robot::RobotModel::load("t1_12dof").unwrap();
    lift::sim::codegen::step_env_wgsl(&lift::sim::codegen::Topology::of(&model))
}

/// The task kernel's generated include of a task preset on its own robot.
fn generated_task_include(task: &str) -> (String, String) {
    let config = lift::envs::TaskConfig::preset(task).unwrap();
    let model = lift::robot::RobotModel::load(&config.robot).unwrap();
    let set = lift::envs::joystick::frames(&model, &config).unwrap();
    let topology = lift::sim::codegen::Topology::of(&model);
    let sizes = lift::sim::ModelSizes::of(&model).wgsl();
    (lift::envs::joystick::include::task_include(&topology, &config, &set, model.nu()).unwrap(), sizes)
}

/// The joystick kernel is validated once per variant (each includes its own observation and
/// reward files); the other kernels once, with the T1-12 step body and sizes.
const JOYSTICK_TASKS: [&str; 4] =
    ["t1-lowdim-joystick", "t1-lowdim-sim-finetune", "t1-joystick", "g1-joystick"];

/// The world-model step kernels' generated body, for t1-lowdim-sim-finetune.
fn generated_wm(path: &str) -> String {
    let config = lift::envs::TaskConfig::preset("t1-lowdim-sim-finetune").unwrap();
    let model = lift::robot::RobotModel::load(&config.robot).unwrap();
    let step = lift::wm::RowStep::new(&config, &model, &lift::envs::VecEnv::default_sim(&config)).unwrap();
    let pass = if path == WmGpu::BACKWARD { WmPass::Backward } else { WmPass::Forward };
    lift::sim::codegen::wm_step_wgsl(
        &lift::sim::codegen::Topology::of(&model),
        &WmGpu::kernel_spec(&step),
        pass,
    )
}

/// The imagination loader's generated body, for t1-lowdim-sim-finetune.
fn generated_judge() -> String {
    let step = crate::support::row_step(&lift::envs::TaskConfig::preset("t1-lowdim-sim-finetune").unwrap());
    lift::ft::judge::Judge::load_body(&step)
}

fn compose_from_disk_for(path: &str, task: &str) -> String {
    let root = shader_root();
    let (include, sizes) = generated_task_include(task);
    compose_with(path, &|p| match p {
        WmGpu::GENERATED => Some(generated_wm(path)),
        lift::ft::judge::Judge::GENERATED => Some(generated_judge()),
        StepPhysics::GENERATED => Some(generated_step()),
        JoystickKernels::GENERATED => Some(include.clone()),
        "sim/model_sizes.wgsl" if path == JoystickKernels::SHADER => Some(sizes.clone()),
        _ => std::fs::read_to_string(root.join(p)).ok(),
    })
    .unwrap_or_else(|e| panic!("{task}: {e}"))
}

fn compose_from_disk(path: &str) -> String {
    compose_from_disk_for(path, JOYSTICK_TASKS[0])
}

fn parse(path: &str) -> naga::Module {
    if path == JoystickKernels::SHADER {
        for task in &JOYSTICK_TASKS[1..] {
            let src = compose_from_disk_for(path, task);
            lift::gpu::validate_wgsl(path, &src).unwrap_or_else(|e| panic!("{task}: {e}"));
        }
    }
    let src = compose_from_disk(path);
    lift::gpu::validate_wgsl(path, &src).unwrap_or_else(|e| panic!("{e}"))
}

/// Named structs of a module: name → (size, [(member, offset)]).
fn structs(module: &naga::Module) -> HashMap<String, (u32, Vec<(String, u32)>)> {
    let mut out = HashMap::new();
    for (_, ty) in module.types.iter() {
        if let (Some(name), naga::TypeInner::Struct { members, span }) = (&ty.name, &ty.inner) {
            let fields = members.iter().map(|m| (m.name.clone().unwrap_or_default(), m.offset)).collect();
            out.insert(name.clone(), (*span, fields));
        }
    }
    out
}

fn all_files() -> Vec<String> {
    let mut files = Vec::new();
    wgsl_files(&shader_root(), &mut files);
    files.sort();
    assert!(!files.is_empty(), "no shaders found under {}", shader_root().display());
    files.iter().map(|f| rel(f)).collect()
}

/// Files that include other files' code need the includer's bindings and constants: shared
/// modules (`common/`) and include-only headers are validated as part of the kernels that
/// include them. Every other file is a kernel and must validate on its own.
fn is_module(path: &str) -> bool {
    path.starts_with("common/")
        || path.starts_with("envs/joystick/")
        || path == "sim/model_sizes.wgsl"
        || path == "wm/vjp.wgsl"
        || path == "wm/common.wgsl"
        || path == "wm/params.wgsl"
}

fn all_modules() -> Vec<(String, naga::Module)> {
    all_files()
        .into_iter()
        .filter(|p| !is_module(p))
        .map(|p| {
            let m = parse(&p);
            (p, m)
        })
        .collect()
}

fn includes(path: &str, out: &mut Vec<String>) {
    if path == JoystickKernels::GENERATED {
        // The generated include pulls in each variant's files.
        for task in JOYSTICK_TASKS {
            for line in generated_task_include(task).0.lines() {
                if let Some(inc) = line.trim().strip_prefix("//!include ") {
                    let inc = inc.trim().to_string();
                    if !out.contains(&inc) {
                        out.push(inc.clone());
                        includes(&inc, out);
                    }
                }
            }
        }
        return;
    }
    let text = std::fs::read_to_string(shader_root().join(path)).unwrap();
    for line in text.lines() {
        if let Some(inc) = line.trim().strip_prefix("//!include ") {
            let inc = inc.trim().to_string();
            if inc == StepPhysics::GENERATED
                || inc == WmGpu::GENERATED
                || inc == lift::ft::judge::Judge::GENERATED
            {
                continue;
            }
            if inc == JoystickKernels::GENERATED {
                includes(&inc, out);
                continue;
            }
            if !out.contains(&inc) {
                out.push(inc.clone());
                includes(&inc, out);
            }
        }
    }
}

#[test]
fn every_shader_validates_and_is_embedded() {
    let modules = all_modules();
    let embedded = lift::gpu::shader::all_paths();
    for path in all_files() {
        assert!(embedded.contains(&path.as_str()), "{path} is not embedded in the binary (rebuild?)");
    }
    // Every shared module is validated through at least one kernel that includes it.
    let mut used = Vec::new();
    for (path, _) in &modules {
        includes(path, &mut used);
    }
    for path in all_files().into_iter().filter(|p| is_module(p)) {
        assert!(used.contains(&path), "{path} is included by no kernel, so nothing validates it");
    }
}

fn check_twin(rust: &StructLayout, wgsl: &(u32, Vec<(String, u32)>), shader: &str) {
    let (size, fields) = wgsl;
    assert_eq!(
        rust.size as u32, *size,
        "struct {} size: Rust {} vs WGSL {} ({shader})",
        rust.name, rust.size, size
    );
    let rust_fields: Vec<(String, u32)> =
        rust.fields.iter().map(|(n, o)| (n.to_string(), *o as u32)).collect();
    assert_eq!(
        &rust_fields, fields,
        "struct {} fields (name, offset): Rust {:?} vs WGSL {:?} ({shader})",
        rust.name, rust_fields, fields
    );
}

#[test]
fn mirrored_structs_match_their_wgsl_twins() {
    let modules = all_modules();
    let twins = lift::mirrored_structs();
    for rust in &twins {
        let mut found = 0;
        for (path, module) in &modules {
            if let Some(w) = structs(module).get(rust.name) {
                check_twin(rust, w, path);
                found += 1;
            }
        }
        assert!(found > 0, "Rust struct {} has no WGSL twin in any shader", rust.name);
    }
    // Every struct a kernel binds as a buffer must have a Rust twin.
    for (path, module) in &modules {
        for (_, var) in module.global_variables.iter() {
            if !matches!(var.space, naga::AddressSpace::Uniform | naga::AddressSpace::Storage { .. }) {
                continue;
            }
            let mut ty = &module.types[var.ty];
            if let naga::TypeInner::Array { base, .. } = ty.inner {
                ty = &module.types[base];
            }
            if let (Some(name), naga::TypeInner::Struct { .. }) = (&ty.name, &ty.inner) {
                assert!(
                    twins.iter().any(|t| t.name == name),
                    "{path}: bound struct {name} has no Rust twin in lift::mirrored_structs()"
                );
            }
        }
    }
}

#[test]
fn workgroup_sizes_match_host_constants_and_every_kernel_is_registered() {
    let modules: HashMap<String, naga::Module> = all_modules().into_iter().collect();
    let kernels = lift::kernels();
    for k in &kernels {
        let module = modules.get(k.shader).unwrap_or_else(|| panic!("kernel shader {} not found", k.shader));
        let ep = module
            .entry_points
            .iter()
            .find(|e| e.name == k.entry)
            .unwrap_or_else(|| panic!("{}: no entry point {}", k.shader, k.entry));
        assert_eq!(
            ep.workgroup_size, k.workgroup_size,
            "{}::{}: WGSL @workgroup_size {:?} vs host WORKGROUP_SIZE {:?}",
            k.shader, k.entry, ep.workgroup_size, k.workgroup_size
        );
    }
    for (path, module) in &modules {
        for ep in &module.entry_points {
            if ep.stage == naga::ShaderStage::Compute {
                assert!(
                    kernels.iter().any(|k| k.shader == path && k.entry == ep.name),
                    "{path}: compute entry point {} is not registered in lift::kernels()",
                    ep.name
                );
            }
        }
    }
}
