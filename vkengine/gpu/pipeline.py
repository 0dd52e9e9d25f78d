"""Shader modules, pipeline layouts and graphics pipelines."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ..data import data_dir
from ..errors import EngineError, out_of_files
from . import choices
from .context import Context
from .handles import DeviceHandle
from .vk import CData, ffi, vk


def load_shader(ctx: Context, name: str) -> CData:
    """A ``VkShaderModule`` from the compiled SPIR-V ``name`` of the engine's shaders
    (``shaders/`` in a checkout, where it is committed; package data once installed)."""
    path = data_dir("shaders") / name
    try:
        code = path.read_bytes()
    except OSError as exc:
        full = out_of_files(exc)
        if full is not None:   # not the installation's fault
            raise EngineError(f"cannot open {path.name}: {full}") from None
        raise EngineError(f"{path}: cannot read compiled shader ({exc.strerror}); reinstall "
                          "vkengine (in a checkout: python shaders/compile.py)") from None
    return vk.vkCreateShaderModule(
        ctx.device, vk.VkShaderModuleCreateInfo(codeSize=len(code), pCode=code), None
    )


class PipelineLayout(DeviceHandle):
    """A ``VkPipelineLayout`` over descriptor set layouts (no push constants)."""

    DESTROY = "vkDestroyPipelineLayout"

    @classmethod
    def create(cls, ctx: Context, set_layouts: list[CData]) -> PipelineLayout:
        info = vk.VkPipelineLayoutCreateInfo(setLayoutCount=len(set_layouts),
                                             pSetLayouts=set_layouts)
        return cls(ctx, vk.vkCreatePipelineLayout(ctx.device, info, None))


@dataclass
class VertexFormat:
    """Interleaved float32 attributes: ``sizes`` components each (e.g. (3, 3, 2))."""

    sizes: tuple[int, ...]

    @property
    def stride(self) -> int:
        return 4 * sum(self.sizes)

    def describe(self) -> tuple[list[CData], list[CData]]:
        binding = vk.VkVertexInputBindingDescription(
            binding=0, stride=self.stride, inputRate=vk.VK_VERTEX_INPUT_RATE_VERTEX)
        fmts = {2: vk.VK_FORMAT_R32G32_SFLOAT, 3: vk.VK_FORMAT_R32G32B32_SFLOAT,
                4: vk.VK_FORMAT_R32G32B32A32_SFLOAT}
        attrs, offset = [], 0
        for loc, n in enumerate(self.sizes):
            attrs.append(vk.VkVertexInputAttributeDescription(
                location=loc, binding=0, format=fmts[n], offset=offset))
            offset += 4 * n
        return [binding], attrs


MESH_FORMAT = VertexFormat((3, 3, 2))   # position, normal, texture coordinates
LINE_FORMAT = VertexFormat((3, 3))      # position, colour


@dataclass
class PipelineDesc:
    """Everything that varies between the engine's pipelines."""

    vert: str
    frag: str
    vertex_format: VertexFormat = field(default_factory=lambda: MESH_FORMAT)
    topology: int = vk.VK_PRIMITIVE_TOPOLOGY_TRIANGLE_LIST
    polygon_mode: int = vk.VK_POLYGON_MODE_FILL
    cull: int = vk.VK_CULL_MODE_BACK_BIT
    depth_write: bool = True
    blend: bool = False
    line_width: float = 1.0
    # Pushes meshes a hair behind overlay lines at the same depth (see renderer).
    depth_bias: float = 0.0
    # Specialization constants (uint32), constant_id 0, 1, ... in both stages.
    constants: tuple[int, ...] = ()


def create_pipeline(ctx: Context, desc: PipelineDesc, layout: CData, render_pass: CData,
                    samples: int) -> CData:
    """A graphics pipeline with dynamic viewport and scissor (resizes need no rebuild)."""
    vert = load_shader(ctx, desc.vert)
    frag = None
    try:
        frag = load_shader(ctx, desc.frag)
        spec = None
        if desc.constants:
            data = np.array(desc.constants, dtype=np.uint32)
            entries = [vk.VkSpecializationMapEntry(constantID=i, offset=4 * i, size=4)
                       for i in range(len(data))]
            spec = vk.VkSpecializationInfo(mapEntryCount=len(entries), pMapEntries=entries,
                                           dataSize=data.nbytes, pData=ffi.from_buffer(data))
        stages = [
            vk.VkPipelineShaderStageCreateInfo(stage=vk.VK_SHADER_STAGE_VERTEX_BIT,
                                               module=vert, pName="main",
                                               pSpecializationInfo=spec),
            vk.VkPipelineShaderStageCreateInfo(stage=vk.VK_SHADER_STAGE_FRAGMENT_BIT,
                                               module=frag, pName="main",
                                               pSpecializationInfo=spec),
        ]
        bindings, attrs = desc.vertex_format.describe()
        vertex_input = vk.VkPipelineVertexInputStateCreateInfo(
            vertexBindingDescriptionCount=len(bindings), pVertexBindingDescriptions=bindings,
            vertexAttributeDescriptionCount=len(attrs), pVertexAttributeDescriptions=attrs)
        assembly = vk.VkPipelineInputAssemblyStateCreateInfo(topology=desc.topology)
        viewport = vk.VkPipelineViewportStateCreateInfo(viewportCount=1, scissorCount=1)
        line_state = None
        if ctx.bresenham_lines:
            line_state = vk.VkPipelineRasterizationLineStateCreateInfoEXT(
                lineRasterizationMode=vk.VK_LINE_RASTERIZATION_MODE_BRESENHAM_EXT)
        # 1 without wideLines, else within lineWidthRange (choices.line_width).
        width = choices.line_width(ctx.limits, desc.line_width)
        raster = vk.VkPipelineRasterizationStateCreateInfo(
            pNext=line_state, polygonMode=desc.polygon_mode, cullMode=desc.cull,
            frontFace=vk.VK_FRONT_FACE_COUNTER_CLOCKWISE, lineWidth=width,
            depthBiasEnable=vk.VK_TRUE if desc.depth_bias else 0,
            depthBiasConstantFactor=desc.depth_bias)
        multisample = vk.VkPipelineMultisampleStateCreateInfo(rasterizationSamples=samples)
        depth = vk.VkPipelineDepthStencilStateCreateInfo(
            depthTestEnable=vk.VK_TRUE, depthWriteEnable=vk.VK_TRUE if desc.depth_write else 0,
            depthCompareOp=vk.VK_COMPARE_OP_LESS)
        mask = (vk.VK_COLOR_COMPONENT_R_BIT | vk.VK_COLOR_COMPONENT_G_BIT
                | vk.VK_COLOR_COMPONENT_B_BIT | vk.VK_COLOR_COMPONENT_A_BIT)
        if desc.blend:
            attachment = vk.VkPipelineColorBlendAttachmentState(
                blendEnable=vk.VK_TRUE,
                srcColorBlendFactor=vk.VK_BLEND_FACTOR_SRC_ALPHA,
                dstColorBlendFactor=vk.VK_BLEND_FACTOR_ONE_MINUS_SRC_ALPHA,
                colorBlendOp=vk.VK_BLEND_OP_ADD,
                srcAlphaBlendFactor=vk.VK_BLEND_FACTOR_ONE,
                dstAlphaBlendFactor=vk.VK_BLEND_FACTOR_ONE_MINUS_SRC_ALPHA,
                alphaBlendOp=vk.VK_BLEND_OP_ADD, colorWriteMask=mask)
        else:
            attachment = vk.VkPipelineColorBlendAttachmentState(colorWriteMask=mask)
        blend = vk.VkPipelineColorBlendStateCreateInfo(attachmentCount=1,
                                                       pAttachments=[attachment])
        dynamic_states = [vk.VK_DYNAMIC_STATE_VIEWPORT, vk.VK_DYNAMIC_STATE_SCISSOR]
        dynamic = vk.VkPipelineDynamicStateCreateInfo(dynamicStateCount=2,
                                                      pDynamicStates=dynamic_states)
        info = vk.VkGraphicsPipelineCreateInfo(
            stageCount=2, pStages=stages, pVertexInputState=vertex_input,
            pInputAssemblyState=assembly, pViewportState=viewport,
            pRasterizationState=raster, pMultisampleState=multisample,
            pDepthStencilState=depth, pColorBlendState=blend, pDynamicState=dynamic,
            layout=layout, renderPass=render_pass, subpass=0)
        return vk.vkCreateGraphicsPipelines(ctx.device, ctx.pipeline_cache, 1, [info], None)[0]
    finally:
        vk.vkDestroyShaderModule(ctx.device, vert, None)
        if frag is not None:
            vk.vkDestroyShaderModule(ctx.device, frag, None)


def create_render_pass(ctx: Context, color_format: int, depth_format: int, samples: int,
                       final_layout: int) -> CData:
    """One subpass: colour (+ resolve when multisampled) and depth.

    The single-sample colour image ends in ``final_layout`` (TRANSFER_SRC for read-back,
    PRESENT_SRC for a swapchain).
    """
    msaa = samples > 1
    attachments = [
        vk.VkAttachmentDescription(
            format=color_format, samples=samples, loadOp=vk.VK_ATTACHMENT_LOAD_OP_CLEAR,
            storeOp=vk.VK_ATTACHMENT_STORE_OP_DONT_CARE if msaa else
            vk.VK_ATTACHMENT_STORE_OP_STORE,
            stencilLoadOp=vk.VK_ATTACHMENT_LOAD_OP_DONT_CARE,
            stencilStoreOp=vk.VK_ATTACHMENT_STORE_OP_DONT_CARE,
            initialLayout=vk.VK_IMAGE_LAYOUT_UNDEFINED,
            finalLayout=vk.VK_IMAGE_LAYOUT_COLOR_ATTACHMENT_OPTIMAL if msaa else final_layout),
        vk.VkAttachmentDescription(
            format=depth_format, samples=samples, loadOp=vk.VK_ATTACHMENT_LOAD_OP_CLEAR,
            storeOp=vk.VK_ATTACHMENT_STORE_OP_DONT_CARE,
            stencilLoadOp=vk.VK_ATTACHMENT_LOAD_OP_DONT_CARE,
            stencilStoreOp=vk.VK_ATTACHMENT_STORE_OP_DONT_CARE,
            initialLayout=vk.VK_IMAGE_LAYOUT_UNDEFINED,
            finalLayout=vk.VK_IMAGE_LAYOUT_DEPTH_STENCIL_ATTACHMENT_OPTIMAL),
    ]
    color_ref = vk.VkAttachmentReference(attachment=0,
                                         layout=vk.VK_IMAGE_LAYOUT_COLOR_ATTACHMENT_OPTIMAL)
    depth_ref = vk.VkAttachmentReference(
        attachment=1, layout=vk.VK_IMAGE_LAYOUT_DEPTH_STENCIL_ATTACHMENT_OPTIMAL)
    resolve_refs = None
    if msaa:
        attachments.append(vk.VkAttachmentDescription(
            format=color_format, samples=vk.VK_SAMPLE_COUNT_1_BIT,
            loadOp=vk.VK_ATTACHMENT_LOAD_OP_DONT_CARE, storeOp=vk.VK_ATTACHMENT_STORE_OP_STORE,
            stencilLoadOp=vk.VK_ATTACHMENT_LOAD_OP_DONT_CARE,
            stencilStoreOp=vk.VK_ATTACHMENT_STORE_OP_DONT_CARE,
            initialLayout=vk.VK_IMAGE_LAYOUT_UNDEFINED, finalLayout=final_layout))
        resolve_refs = [vk.VkAttachmentReference(
            attachment=2, layout=vk.VK_IMAGE_LAYOUT_COLOR_ATTACHMENT_OPTIMAL)]
    subpass = vk.VkSubpassDescription(
        pipelineBindPoint=vk.VK_PIPELINE_BIND_POINT_GRAPHICS, colorAttachmentCount=1,
        pColorAttachments=[color_ref], pResolveAttachments=resolve_refs,
        pDepthStencilAttachment=depth_ref)
    stages = (vk.VK_PIPELINE_STAGE_COLOR_ATTACHMENT_OUTPUT_BIT
              | vk.VK_PIPELINE_STAGE_EARLY_FRAGMENT_TESTS_BIT
              | vk.VK_PIPELINE_STAGE_LATE_FRAGMENT_TESTS_BIT)
    access = (vk.VK_ACCESS_COLOR_ATTACHMENT_WRITE_BIT
              | vk.VK_ACCESS_DEPTH_STENCIL_ATTACHMENT_WRITE_BIT)
    deps = [
        # The previous frame's attachment writes and its copy out of the colour image
        # (offscreen read-back, window blit) finish before this frame writes again.
        vk.VkSubpassDependency(srcSubpass=vk.VK_SUBPASS_EXTERNAL, dstSubpass=0,
                               srcStageMask=stages | vk.VK_PIPELINE_STAGE_TRANSFER_BIT,
                               dstStageMask=stages, srcAccessMask=access,
                               dstAccessMask=access),
        vk.VkSubpassDependency(srcSubpass=0, dstSubpass=vk.VK_SUBPASS_EXTERNAL,
                               srcStageMask=vk.VK_PIPELINE_STAGE_COLOR_ATTACHMENT_OUTPUT_BIT,
                               dstStageMask=vk.VK_PIPELINE_STAGE_TRANSFER_BIT,
                               srcAccessMask=vk.VK_ACCESS_COLOR_ATTACHMENT_WRITE_BIT,
                               dstAccessMask=vk.VK_ACCESS_TRANSFER_READ_BIT),
    ]
    info = vk.VkRenderPassCreateInfo(attachmentCount=len(attachments), pAttachments=attachments,
                                     subpassCount=1, pSubpasses=[subpass],
                                     dependencyCount=len(deps), pDependencies=deps)
    return vk.vkCreateRenderPass(ctx.device, info, None)


__all__ = ["LINE_FORMAT", "MESH_FORMAT", "PipelineDesc", "PipelineLayout", "VertexFormat",
           "create_pipeline", "create_render_pass", "load_shader"]
