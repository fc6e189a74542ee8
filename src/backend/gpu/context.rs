//! Owns device setup (instance -> adapter -> device, in [`request_device`]) and the
//! long-lived GPU objects built once per device ([`Kernels`]: shader module, bind group
//! layout, pipelines), plus the capture of device loss and uncaptured errors so that a
//! failing device turns into `Err` instead of a panic.

use std::sync::{Arc, Mutex};

use super::shader;
use crate::error::Error;

/// What the sweeper prints about the adapter.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct AdapterSummary {
    pub name: String,
    pub backend: String,
    /// A CPU implementation (`DeviceType::Cpu`, e.g. Mesa lavapipe).
    pub software: bool,
}

impl AdapterSummary {
    pub fn from_info(info: &wgpu::AdapterInfo) -> AdapterSummary {
        AdapterSummary {
            name: info.name.clone(),
            backend: info.backend.to_string(),
            software: info.device_type == wgpu::DeviceType::Cpu,
        }
    }
}

/// Instance -> adapter -> device. `Ok(None)` when no (acceptable) adapter exists;
/// software adapters are taken only with `allow_software`, hardware ones first.
pub async fn request_device(
    allow_software: bool,
) -> Result<Option<(wgpu::Device, wgpu::Queue, AdapterSummary)>, Error> {
    let instance = wgpu::Instance::new(wgpu::InstanceDescriptor {
        backends: wgpu::Backends::VULKAN | wgpu::Backends::GL,
        ..wgpu::InstanceDescriptor::new_without_display_handle()
    });
    let mut adapters = instance.enumerate_adapters(wgpu::Backends::all()).await;
    // Hardware first, then Vulkan before GL.
    let rank = |a: &wgpu::Adapter| {
        let info = a.get_info();
        let kind = match info.device_type {
            wgpu::DeviceType::DiscreteGpu => 0,
            wgpu::DeviceType::IntegratedGpu => 1,
            wgpu::DeviceType::VirtualGpu | wgpu::DeviceType::Other => 2,
            wgpu::DeviceType::Cpu => 3,
        };
        (kind, u8::from(info.backend != wgpu::Backend::Vulkan))
    };
    adapters.sort_by_key(rank);
    let mut last_err = None;
    for adapter in adapters {
        let info = adapter.get_info();
        if info.device_type == wgpu::DeviceType::Cpu && !allow_software {
            continue;
        }
        // Compute shaders are needed; GL adapters without them are skipped.
        if !adapter
            .get_downlevel_capabilities()
            .flags
            .contains(wgpu::DownlevelFlags::COMPUTE_SHADERS)
        {
            continue;
        }
        let desc = wgpu::DeviceDescriptor {
            label: Some("elevib"),
            required_features: wgpu::Features::empty(),
            required_limits: adapter.limits(),
            ..Default::default()
        };
        match adapter.request_device(&desc).await {
            Ok((device, queue)) => {
                return Ok(Some((device, queue, AdapterSummary::from_info(&info))));
            }
            Err(e) => last_err = Some(format!("{} ({}): {e}", info.name, info.backend)),
        }
    }
    match last_err {
        Some(e) => Err(Error::Gpu(format!("no GPU device could be opened: {e}"))),
        None => Ok(None),
    }
}

/// The name of a software adapter when that is the only kind there is (`None` when a
/// hardware adapter exists or none at all): for `auto`'s message.
pub fn software_only() -> Option<String> {
    let instance = wgpu::Instance::new(wgpu::InstanceDescriptor {
        backends: wgpu::Backends::VULKAN | wgpu::Backends::GL,
        ..wgpu::InstanceDescriptor::new_without_display_handle()
    });
    let adapters = pollster::block_on(instance.enumerate_adapters(wgpu::Backends::all()));
    let infos: Vec<wgpu::AdapterInfo> = adapters.iter().map(|a| a.get_info()).collect();
    if infos.iter().any(|i| i.device_type != wgpu::DeviceType::Cpu) {
        return None;
    }
    infos.first().map(|i| i.name.clone())
}

/// Sticky error reports from wgpu callbacks.
#[derive(Debug, Default)]
pub struct Faults {
    /// Device lost: the context is unusable from then on.
    pub lost: Mutex<Option<String>>,
    /// First uncaptured error (validation, out of memory) since the last check.
    pub error: Mutex<Option<String>>,
}

impl Faults {
    /// Installs the callbacks on `device`.
    pub fn install(device: &wgpu::Device) -> Arc<Faults> {
        let faults = Arc::new(Faults::default());
        let f = faults.clone();
        device.set_device_lost_callback(move |reason, msg| {
            if let Ok(mut g) = f.lost.lock() {
                g.get_or_insert(format!("GPU device lost ({reason:?}): {msg}"));
            }
        });
        let f = faults.clone();
        device.on_uncaptured_error(Arc::new(move |e: wgpu::Error| {
            let kind = match e {
                wgpu::Error::OutOfMemory { .. } => "GPU out of memory",
                wgpu::Error::Validation { .. } => "GPU validation error",
                wgpu::Error::Internal { .. } => "GPU internal error",
            };
            if let Ok(mut g) = f.error.lock() {
                g.get_or_insert(format!("{kind}: {e}"));
            }
        }));
        faults
    }

    /// `Err` if the device was lost (sticky) or an error was reported (cleared).
    pub fn check(&self) -> Result<(), Error> {
        if let Some(m) = self.lost.lock().ok().and_then(|g| g.clone()) {
            return Err(Error::Gpu(m));
        }
        if let Some(m) = self.error.lock().ok().and_then(|mut g| g.take()) {
            return Err(Error::Gpu(m));
        }
        Ok(())
    }
}

/// Which kernel runs the steps.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Kernel {
    /// One variant per invocation, a workgroup of variants sharing a model (`rk4_lanes`).
    Lanes,
    /// One variant per workgroup, lanes over slots and outputs (`rk4_group`).
    Group,
}

impl Kernel {
    pub const ALL: [Kernel; 2] = [Kernel::Lanes, Kernel::Group];

    pub fn entry(self) -> &'static str {
        match self {
            Kernel::Lanes => "rk4_lanes",
            Kernel::Group => "rk4_group",
        }
    }

    pub fn name(self) -> &'static str {
        match self {
            Kernel::Lanes => "lanes",
            Kernel::Group => "group",
        }
    }
}

/// What `--kernel` asks for: one kernel, or `auto` (the faster on a probe of the first
/// batch).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum KernelChoice {
    Auto,
    Fixed(Kernel),
}

impl KernelChoice {
    pub const NAMES: &'static str = "auto, lanes or group";

    pub fn parse(s: &str) -> Option<KernelChoice> {
        Some(match s {
            "auto" => KernelChoice::Auto,
            "lanes" => KernelChoice::Fixed(Kernel::Lanes),
            "group" => KernelChoice::Fixed(Kernel::Group),
            _ => return None,
        })
    }
}

/// Objects built once per device.
pub struct Kernels {
    pub layout: wgpu::BindGroupLayout,
    pub init: wgpu::ComputePipeline,
    pub lanes: wgpu::ComputePipeline,
    pub group: wgpu::ComputePipeline,
}

fn storage(binding: u32, read_only: bool) -> wgpu::BindGroupLayoutEntry {
    wgpu::BindGroupLayoutEntry {
        binding,
        visibility: wgpu::ShaderStages::COMPUTE,
        ty: wgpu::BindingType::Buffer {
            ty: wgpu::BufferBindingType::Storage { read_only },
            has_dynamic_offset: false,
            min_binding_size: None,
        },
        count: None,
    }
}

impl Kernels {
    pub fn new(device: &wgpu::Device) -> Kernels {
        let src = shader::rk4_source();
        let module = device.create_shader_module(wgpu::ShaderModuleDescriptor {
            label: Some("rk4.wgsl"),
            source: wgpu::ShaderSource::Wgsl(src.into()),
        });
        let layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("rk4 bindings"),
            entries: &[
                wgpu::BindGroupLayoutEntry {
                    binding: 0,
                    visibility: wgpu::ShaderStages::COMPUTE,
                    ty: wgpu::BindingType::Buffer {
                        ty: wgpu::BufferBindingType::Uniform,
                        has_dynamic_offset: false,
                        min_binding_size: None,
                    },
                    count: None,
                },
                storage(1, true),
                storage(2, true),
                storage(3, true),
                storage(4, true),
                storage(5, false),
            ],
        });
        let pl = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some("rk4 layout"),
            bind_group_layouts: &[Some(&layout)],
            immediate_size: 0,
        });
        let pipeline = |entry: &str| {
            device.create_compute_pipeline(&wgpu::ComputePipelineDescriptor {
                label: Some(entry),
                layout: Some(&pl),
                module: &module,
                entry_point: Some(entry),
                compilation_options: Default::default(),
                cache: None,
            })
        };
        Kernels {
            init: pipeline("init"),
            lanes: pipeline(Kernel::Lanes.entry()),
            group: pipeline(Kernel::Group.entry()),
            layout,
        }
    }

    pub fn pipeline(&self, k: Kernel) -> &wgpu::ComputePipeline {
        match k {
            Kernel::Lanes => &self.lanes,
            Kernel::Group => &self.group,
        }
    }
}
