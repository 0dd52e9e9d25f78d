"""Descriptor set layouts, a pool and the writes the renderer needs.

Allocated sets are counted in a ``tally.Tally`` (the one passed, else the context's).
"""

from __future__ import annotations

from .context import Context
from .tally import Tally
from .vk import CData, VkBuffer, VkDescriptorSet, VkDescriptorSetLayout, VkImageView, VkSampler, vk

UBO = vk.VK_DESCRIPTOR_TYPE_UNIFORM_BUFFER
SSBO = vk.VK_DESCRIPTOR_TYPE_STORAGE_BUFFER
SAMPLER = vk.VK_DESCRIPTOR_TYPE_COMBINED_IMAGE_SAMPLER
ALL = vk.VK_SHADER_STAGE_VERTEX_BIT | vk.VK_SHADER_STAGE_FRAGMENT_BIT


def create_layout(ctx: Context, types: list[int], stages: int = ALL,
                  immutable_sampler: VkSampler | None = None) -> VkDescriptorSetLayout:
    """A set layout with one descriptor per entry of ``types``, at bindings 0, 1, ...

    ``immutable_sampler`` is baked into every combined-image-sampler binding.
    """
    samplers = [immutable_sampler] if immutable_sampler is not None else None
    bindings = [vk.VkDescriptorSetLayoutBinding(
        binding=i, descriptorType=t, descriptorCount=1, stageFlags=stages,
        pImmutableSamplers=samplers if t == SAMPLER else None)
        for i, t in enumerate(types)]
    info = vk.VkDescriptorSetLayoutCreateInfo(bindingCount=len(bindings), pBindings=bindings)
    return VkDescriptorSetLayout(vk.vkCreateDescriptorSetLayout(ctx.device, info, None))


def create_pool(ctx: Context, sets: int, counts: dict[int, int]) -> CData:
    sizes = [vk.VkDescriptorPoolSize(type=t, descriptorCount=max(n, 1)) for t, n in
             counts.items()]
    info = vk.VkDescriptorPoolCreateInfo(maxSets=max(sets, 1), poolSizeCount=len(sizes),
                                         pPoolSizes=sizes)
    return vk.vkCreateDescriptorPool(ctx.device, info, None)


def allocate_sets(ctx: Context, pool: CData, layout: VkDescriptorSetLayout, count: int,
                  tally: Tally | None = None) -> list[VkDescriptorSet]:
    """``count`` sets of ``layout`` from ``pool``, counted in ``tally`` (default:
    ``ctx.tally``); they are freed with the pool."""
    if count == 0:
        return []
    info = vk.VkDescriptorSetAllocateInfo(descriptorPool=pool, descriptorSetCount=count,
                                          pSetLayouts=[layout] * count)
    sets = list(vk.vkAllocateDescriptorSets(ctx.device, info))
    (ctx.tally if tally is None else tally).add(descriptor_sets=count)
    return sets


def write_buffers(ctx: Context, dset: VkDescriptorSet,
                  buffers: list[tuple[int, VkBuffer, int]]) -> None:
    """Bind ``(type, VkBuffer, size)`` at bindings 0, 1, ... of ``dset``."""
    infos = [vk.VkDescriptorBufferInfo(buffer=b, offset=0, range=size) for _, b, size in buffers]
    writes = [vk.VkWriteDescriptorSet(dstSet=dset, dstBinding=i, dstArrayElement=0,
                                      descriptorCount=1, descriptorType=t,
                                      pBufferInfo=[infos[i]])
              for i, (t, _, _) in enumerate(buffers)]
    vk.vkUpdateDescriptorSets(ctx.device, len(writes), writes, 0, None)


def write_image(ctx: Context, dset: VkDescriptorSet, view: VkImageView, sampler: VkSampler
                ) -> None:
    info = vk.VkDescriptorImageInfo(sampler=sampler, imageView=view,
                                    imageLayout=vk.VK_IMAGE_LAYOUT_SHADER_READ_ONLY_OPTIMAL)
    write = vk.VkWriteDescriptorSet(dstSet=dset, dstBinding=0, dstArrayElement=0,
                                    descriptorCount=1, descriptorType=SAMPLER,
                                    pImageInfo=[info])
    vk.vkUpdateDescriptorSets(ctx.device, 1, [write], 0, None)


__all__ = ["ALL", "SAMPLER", "SSBO", "UBO", "allocate_sets", "create_layout", "create_pool",
           "write_buffers", "write_image"]
