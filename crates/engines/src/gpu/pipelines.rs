//! The compute pipelines, built once per engine: one shader module per [`Kernel`] (the generated
//! header plus its WGSL files), one explicit `BindGroupLayout` and `PipelineLayout` per kernel
//! from [`Kernel::bindings`] (every entry point of a kernel shares them), and bind groups made
//! against those layouts.

use super::context::device_err;
use super::layout::{Binding, BindingKind, Kernel};
use crate::engine::Precision;
use hsm_model::error::EngineError;
use std::num::NonZeroU64;

/// One entry point and the bind-group layout of its kernel.
pub(super) struct Pipeline {
    pub kernel: Kernel,
    pub pipeline: wgpu::ComputePipeline,
    bind_layout: wgpu::BindGroupLayout,
}

/// Every pipeline of the engine.
pub(super) struct Pipelines {
    pub eaf_grid: Pipeline,
    pub eaf_pairs: Pipeline,
    pub geaf: Pipeline,
    pub mc_draw: Pipeline,
    pub mc_rows: Pipeline,
    pub mc_group: Pipeline,
    pub mc_merge: Pipeline,
    pub philox: Pipeline,
    pub exact_draw: Pipeline,
    pub exact_solve: Pipeline,
    pub design_gen: Pipeline,
    pub workspace: Pipeline,
    pub full_reduce: Pipeline,
    pub room: Pipeline,
}

fn layout_entry(b: &Binding) -> wgpu::BindGroupLayoutEntry {
    let ty = match b.kind {
        BindingKind::Uniform(_) => wgpu::BufferBindingType::Uniform,
        BindingKind::ReadOnly => wgpu::BufferBindingType::Storage { read_only: true },
        BindingKind::ReadWrite => wgpu::BufferBindingType::Storage { read_only: false },
    };
    let min_binding_size = match b.kind {
        BindingKind::Uniform(size) => NonZeroU64::new(size),
        _ => None,
    };
    wgpu::BindGroupLayoutEntry {
        binding: b.binding,
        visibility: wgpu::ShaderStages::COMPUTE,
        ty: wgpu::BindingType::Buffer {
            ty,
            has_dynamic_offset: false,
            min_binding_size,
        },
        count: None,
    }
}

impl Pipelines {
    /// Compile every kernel at `precision` (kernels without an f64 variant in f32).
    pub fn new(device: &wgpu::Device, precision: Precision) -> Result<Pipelines, EngineError> {
        let scope = device.push_error_scope(wgpu::ErrorFilter::Validation);
        let program = |k: Kernel| {
            let module = device.create_shader_module(wgpu::ShaderModuleDescriptor {
                label: Some(k.entry_points()[0]),
                source: wgpu::ShaderSource::Wgsl(k.source(precision).into()),
            });
            let entries: Vec<_> = k.bindings().iter().map(layout_entry).collect();
            let bind_layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
                label: Some(k.entry_points()[0]),
                entries: &entries,
            });
            let layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
                label: Some(k.entry_points()[0]),
                bind_group_layouts: &[Some(&bind_layout)],
                immediate_size: 0,
            });
            (k, module, bind_layout, layout)
        };
        let pipe = |p: &(
            Kernel,
            wgpu::ShaderModule,
            wgpu::BindGroupLayout,
            wgpu::PipelineLayout,
        ),
                    entry: &str| {
            let (kernel, module, bind_layout, layout) = p;
            debug_assert!(kernel.entry_points().contains(&entry));
            Pipeline {
                kernel: *kernel,
                pipeline: device.create_compute_pipeline(&wgpu::ComputePipelineDescriptor {
                    label: Some(entry),
                    layout: Some(layout),
                    module,
                    entry_point: Some(entry),
                    compilation_options: Default::default(),
                    cache: None,
                }),
                bind_layout: bind_layout.clone(),
            }
        };
        let eaf = program(Kernel::Eaf);
        let geaf = program(Kernel::Geaf);
        let mc = program(Kernel::MonteCarlo);
        let philox = program(Kernel::Philox);
        let exact = program(Kernel::Exact);
        let gen = program(Kernel::DesignGen);
        let workspace = program(Kernel::Workspace);
        let reduce = program(Kernel::Reduce);
        let room = program(Kernel::Room);
        let pipes = Pipelines {
            eaf_grid: pipe(&eaf, "eaf_grid"),
            eaf_pairs: pipe(&eaf, "eaf_pairs"),
            geaf: pipe(&geaf, "geaf_census"),
            mc_draw: pipe(&mc, "mc_draw"),
            mc_rows: pipe(&mc, "mc_rows"),
            mc_group: pipe(&mc, "mc_group"),
            mc_merge: pipe(&mc, "mc_merge"),
            philox: pipe(&philox, "philox_blocks"),
            exact_draw: pipe(&exact, "exact_draw"),
            exact_solve: pipe(&exact, "exact_solve"),
            design_gen: pipe(&gen, "design_gen"),
            workspace: pipe(&workspace, "workspace_points"),
            full_reduce: pipe(&reduce, "full_reduce"),
            room: pipe(&room, "room_columns"),
        };
        if let Some(e) = pollster::block_on(scope.pop()) {
            return Err(device_err("cannot build the compute pipelines", e));
        }
        Ok(pipes)
    }
}

impl Pipeline {
    /// A bind group of this pipeline's kernel: `buffers[i]` (buffer, bytes bound from offset
    /// 0) is binding i of [`Kernel::bindings`] (a uniform at the size of its struct).
    pub fn bind_group(
        &self,
        device: &wgpu::Device,
        buffers: &[(&wgpu::Buffer, u64)],
    ) -> wgpu::BindGroup {
        let bindings = self.kernel.bindings();
        assert_eq!(
            buffers.len(),
            bindings.len(),
            "{:?}: one buffer per binding",
            self.kernel
        );
        let entries: Vec<wgpu::BindGroupEntry> = bindings
            .iter()
            .zip(buffers)
            .map(|(b, (buffer, size))| {
                if let BindingKind::Uniform(s) = b.kind {
                    debug_assert_eq!(*size, s, "{:?} {}: uniform size", self.kernel, b.name);
                }
                wgpu::BindGroupEntry {
                    binding: b.binding,
                    resource: wgpu::BindingResource::Buffer(wgpu::BufferBinding {
                        buffer,
                        offset: 0,
                        size: NonZeroU64::new((*size).max(4)),
                    }),
                }
            })
            .collect();
        device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: None,
            layout: &self.bind_layout,
            entries: &entries,
        })
    }
}
