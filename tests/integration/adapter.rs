//! Adapter choice on this machine: the software adapter is found and reported for what it is.

use lift::gpu::{AdapterChoice, GpuContext, GpuError};

#[test]
fn chosen_adapter_is_reported_and_runs_a_submit() {
    let Some(ctx) = crate::gpu!() else { return };
    println!("adapter: {}", ctx.describe());
    assert!(!ctx.summary.name.is_empty());
    assert!(ctx.adapters_seen.iter().any(|a| a.name == ctx.summary.name));
    // An empty submit completes: the queue is alive.
    ctx.queue.submit([]);
    ctx.wait_idle().unwrap();
}

#[test]
fn cpu_choice_gives_a_software_adapter_and_gpu_choice_errors_without_hardware() {
    if crate::gpu!().is_none() {
        return;
    }
    let cpu = GpuContext::new(AdapterChoice::Cpu).expect("software adapter");
    assert!(cpu.is_software(), "{} is not a CPU adapter", cpu.describe());
    let any_hw = cpu.adapters_seen.iter().any(|a| !a.software);
    match GpuContext::new(AdapterChoice::Gpu) {
        Ok(g) => assert!(any_hw && !g.is_software()),
        Err(e) => {
            assert!(!any_hw);
            assert!(matches!(e, GpuError::NoHardwareAdapter(_)));
            assert!(e.to_string().contains("no hardware GPU adapter was found"), "{e}");
        }
    }
}

#[test]
fn adapter_choice_parses_and_rejects_naming_the_value_and_the_flag() {
    assert_eq!("CPU".parse::<AdapterChoice>().unwrap(), AdapterChoice::Cpu);
    assert_eq!(" auto ".parse::<AdapterChoice>().unwrap(), AdapterChoice::Auto);
    // The library names its field; the command line adds the flag.
    let e = "tpu".parse::<AdapterChoice>().unwrap_err().to_string();
    assert!(e.contains("adapter choice") && e.contains("tpu") && !e.contains("--"), "{e}");
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_lift"))
        .args(["--adapter", "tpu", "info"])
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success() && err.contains("--adapter") && err.contains("tpu"), "{err}");
}
