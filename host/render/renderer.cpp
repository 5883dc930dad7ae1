#include "host/render/renderer.h"

#include <array>
#include <cmath>
#include <cstring>
#include <limits>

#include "host/core/vk_error.h"
#include "shaders/render_surface_fs.spv.h"
#include "shaders/render_surface_vs.spv.h"

namespace facexfer::render {

namespace {

// One vertex per triangle corner: corner k of triangle t is vertex 3t + k, which is how the
// vertex shader knows the triangle id and the corner's barycentric coordinates.
struct CornerVertex {
  float position[3];
  float normal[3];
  float uv[2];
  float albedo[3];
};
static_assert(sizeof(CornerVertex) == 44);

struct PushConstants {
  float clip_from_model[16];    // column-major, as GLSL's mat4
  float camera_from_model[16];  // rigid: its 3x3 part turns normals too
};
static_assert(sizeof(PushConstants) == 128);  // the guaranteed minimum push-constant size

constexpr VkFormat kColorFormat = VK_FORMAT_R8G8B8A8_UNORM;
constexpr VkFormat kTriangleFormat = VK_FORMAT_R32_SINT;
constexpr VkFormat kBaryFormat = VK_FORMAT_R32G32_SFLOAT;
constexpr VkFormat kDepthOutFormat = VK_FORMAT_R32_SFLOAT;
constexpr VkFormat kZBufferFormat = VK_FORMAT_D32_SFLOAT;
constexpr VkFormat kTextureFormat = VK_FORMAT_R8G8B8A8_UNORM;

// Bytes per pixel of the four read-back targets, in readback-buffer order.
constexpr std::array<VkDeviceSize, 4> kTargetBytes = {4, 4, 8, 4};

Result<ShaderModule> make_shader(VkDevice dev, std::span<const uint32_t> spirv) {
  VkShaderModuleCreateInfo ci{VK_STRUCTURE_TYPE_SHADER_MODULE_CREATE_INFO};
  ci.codeSize = spirv.size_bytes();
  ci.pCode = spirv.data();
  VkShaderModule m = VK_NULL_HANDLE;
  VK_RETURN_IF_ERROR(vkCreateShaderModule(dev, &ci, nullptr, &m));
  return ShaderModule(dev, m);
}

Status check_format(VkPhysicalDevice pd, VkFormat format, VkFormatFeatureFlags want, const char* what) {
  VkFormatProperties props;
  vkGetPhysicalDeviceFormatProperties(pd, format, &props);
  if ((props.optimalTilingFeatures & want) != want) {
    return error(std::string("the Vulkan device cannot use format ") + std::to_string(format) + " as " + what);
  }
  return ok_status();
}

void image_barrier(VkCommandBuffer cb, VkImage image, VkImageLayout from, VkImageLayout to, VkAccessFlags src_access,
                   VkAccessFlags dst_access, VkPipelineStageFlags src_stage, VkPipelineStageFlags dst_stage) {
  VkImageMemoryBarrier b{VK_STRUCTURE_TYPE_IMAGE_MEMORY_BARRIER};
  b.srcAccessMask = src_access;
  b.dstAccessMask = dst_access;
  b.oldLayout = from;
  b.newLayout = to;
  b.srcQueueFamilyIndex = VK_QUEUE_FAMILY_IGNORED;
  b.dstQueueFamilyIndex = VK_QUEUE_FAMILY_IGNORED;
  b.image = image;
  b.subresourceRange = {VK_IMAGE_ASPECT_COLOR_BIT, 0, 1, 0, 1};
  vkCmdPipelineBarrier(cb, src_stage, dst_stage, 0, 0, nullptr, 0, nullptr, 1, &b);
}

// Uploads RGBA8 pixels into a new sampled image (left in SHADER_READ_ONLY_OPTIMAL).
Result<Image> upload_texture(const vk::Device& device, const ImageRGBA8& tex) {
  if (tex.width <= 0 || tex.height <= 0 ||
      tex.pixels.size() != size_t{4} * static_cast<size_t>(tex.width) * static_cast<size_t>(tex.height)) {
    return error("texture: " + std::to_string(tex.width) + "x" + std::to_string(tex.height) + " RGBA8 needs " +
                 std::to_string(4ll * tex.width * tex.height) + " bytes, has " + std::to_string(tex.pixels.size()));
  }
  FX_ASSIGN_OR_RETURN(Image image, Image::create(device, kTextureFormat, static_cast<uint32_t>(tex.width),
                                                 static_cast<uint32_t>(tex.height),
                                                 VK_IMAGE_USAGE_SAMPLED_BIT | VK_IMAGE_USAGE_TRANSFER_DST_BIT,
                                                 VK_IMAGE_ASPECT_COLOR_BIT));
  FX_ASSIGN_OR_RETURN(HostBuffer staging,
                      HostBuffer::create(device, tex.pixels.size(), VK_BUFFER_USAGE_TRANSFER_SRC_BIT));
  std::memcpy(staging.mapped(), tex.pixels.data(), tex.pixels.size());
  FX_RETURN_IF_ERROR(device.run_commands([&](VkCommandBuffer cb) {
    image_barrier(cb, image.handle(), VK_IMAGE_LAYOUT_UNDEFINED, VK_IMAGE_LAYOUT_TRANSFER_DST_OPTIMAL, 0,
                  VK_ACCESS_TRANSFER_WRITE_BIT, VK_PIPELINE_STAGE_TOP_OF_PIPE_BIT, VK_PIPELINE_STAGE_TRANSFER_BIT);
    VkBufferImageCopy region{};
    region.imageSubresource = {VK_IMAGE_ASPECT_COLOR_BIT, 0, 0, 1};
    region.imageExtent = {image.width(), image.height(), 1};
    vkCmdCopyBufferToImage(cb, staging.handle(), image.handle(), VK_IMAGE_LAYOUT_TRANSFER_DST_OPTIMAL, 1, &region);
    image_barrier(cb, image.handle(), VK_IMAGE_LAYOUT_TRANSFER_DST_OPTIMAL, VK_IMAGE_LAYOUT_SHADER_READ_ONLY_OPTIMAL,
                  VK_ACCESS_TRANSFER_WRITE_BIT, VK_ACCESS_SHADER_READ_BIT, VK_PIPELINE_STAGE_TRANSFER_BIT,
                  VK_PIPELINE_STAGE_FRAGMENT_SHADER_BIT);
  }));
  return image;
}

}  // namespace

MatrixX3f smooth_vertex_normals(const Mesh& mesh) {
  MatrixX3f n = MatrixX3f::Zero(mesh.V.rows(), 3);
  for (Eigen::Index t = 0; t < mesh.F.rows(); ++t) {
    const Eigen::Vector3f a = mesh.V.row(mesh.F(t, 0)), b = mesh.V.row(mesh.F(t, 1)), c = mesh.V.row(mesh.F(t, 2));
    const Eigen::RowVector3f fn = (b - a).cross(c - a).transpose();  // length = 2 * area: area weighting
    for (int k = 0; k < 3; ++k) n.row(mesh.F(t, k)) += fn;
  }
  for (Eigen::Index v = 0; v < n.rows(); ++v) {
    const float len = n.row(v).norm();
    if (len > 0.f) n.row(v) /= len;
  }
  return n;
}

// ------------------------------------------------------------------------------ RenderImages
SurfacePoint RenderImages::surface_point(int x, int y) const {
  const size_t i = static_cast<size_t>(y) * width + x;
  SurfacePoint p;
  p.triangle = triangle[i];
  if (p.triangle < 0) {
    p.triangle = -1;
    return p;
  }
  const float b1 = bary[2 * i], b2 = bary[2 * i + 1];
  p.bary = Eigen::Vector3f(1.f - b1 - b2, b1, b2);
  return p;
}

std::optional<Eigen::Vector2i> RenderImages::nearest_covered(int x, int y, int max_radius) const {
  std::optional<Eigen::Vector2i> best;
  long best_d2 = std::numeric_limits<long>::max();
  for (int r = 0; r <= max_radius; ++r) {
    // Ring r holds the pixels at Chebyshev distance r; the Euclidean nearest lies within ring
    // ceil(best * sqrt 2) once a hit is known, so scanning stops when r*r exceeds best_d2.
    if (best && static_cast<long>(r) * r > best_d2) break;
    for (int dy = -r; dy <= r; ++dy) {
      for (int dx = -r; dx <= r; ++dx) {
        if (std::max(std::abs(dx), std::abs(dy)) != r) continue;
        const int px = x + dx, py = y + dy;
        if (!inside(px, py) || triangle_at(px, py) < 0) continue;
        const long d2 = static_cast<long>(dx) * dx + static_cast<long>(dy) * dy;
        if (d2 < best_d2 || (d2 == best_d2 && (py < best->y() || (py == best->y() && px < best->x())))) {
          best_d2 = d2;
          best = Eigen::Vector2i(px, py);
        }
      }
    }
  }
  return best;
}

// ---------------------------------------------------------------------------------- Renderer
Result<Renderer> Renderer::create(const vk::Device& device) {
  const VkDevice dev = device.handle();
  const VkPhysicalDevice pd = device.instance().physical_device(device.info().index);
  {
    uint32_t nq = 0;
    vkGetPhysicalDeviceQueueFamilyProperties(pd, &nq, nullptr);
    std::vector<VkQueueFamilyProperties> q(nq);
    vkGetPhysicalDeviceQueueFamilyProperties(pd, &nq, q.data());
    if (device.queue_family() >= nq || !(q[device.queue_family()].queueFlags & VK_QUEUE_GRAPHICS_BIT)) {
      return error("the renderer needs a graphics queue, but " + device.info().name + "'s queue family " +
                   std::to_string(device.queue_family()) + " is compute-only");
    }
  }
  FX_RETURN_IF_ERROR(check_format(pd, kColorFormat, VK_FORMAT_FEATURE_COLOR_ATTACHMENT_BIT, "colour target"));
  FX_RETURN_IF_ERROR(check_format(pd, kTriangleFormat, VK_FORMAT_FEATURE_COLOR_ATTACHMENT_BIT, "triangle-id target"));
  FX_RETURN_IF_ERROR(check_format(pd, kBaryFormat, VK_FORMAT_FEATURE_COLOR_ATTACHMENT_BIT, "barycentric target"));
  FX_RETURN_IF_ERROR(check_format(pd, kDepthOutFormat, VK_FORMAT_FEATURE_COLOR_ATTACHMENT_BIT, "depth target"));
  FX_RETURN_IF_ERROR(check_format(pd, kZBufferFormat, VK_FORMAT_FEATURE_DEPTH_STENCIL_ATTACHMENT_BIT, "depth buffer"));
  FX_RETURN_IF_ERROR(check_format(pd, kTextureFormat,
                                  VK_FORMAT_FEATURE_SAMPLED_IMAGE_BIT | VK_FORMAT_FEATURE_SAMPLED_IMAGE_FILTER_LINEAR_BIT,
                                  "texture"));

  Renderer r;
  r.device_ = &device;

  // Descriptor set 0: binding 0 = the albedo texture.
  {
    VkDescriptorSetLayoutBinding b{};
    b.binding = 0;
    b.descriptorType = VK_DESCRIPTOR_TYPE_COMBINED_IMAGE_SAMPLER;
    b.descriptorCount = 1;
    b.stageFlags = VK_SHADER_STAGE_FRAGMENT_BIT;
    VkDescriptorSetLayoutCreateInfo ci{VK_STRUCTURE_TYPE_DESCRIPTOR_SET_LAYOUT_CREATE_INFO};
    ci.bindingCount = 1;
    ci.pBindings = &b;
    VkDescriptorSetLayout l = VK_NULL_HANDLE;
    VK_RETURN_IF_ERROR(vkCreateDescriptorSetLayout(dev, &ci, nullptr, &l));
    r.set_layout_ = DescriptorSetLayout(dev, l);
  }
  {
    VkPushConstantRange range{VK_SHADER_STAGE_VERTEX_BIT, 0, sizeof(PushConstants)};
    VkDescriptorSetLayout sl = r.set_layout_.get();
    VkPipelineLayoutCreateInfo ci{VK_STRUCTURE_TYPE_PIPELINE_LAYOUT_CREATE_INFO};
    ci.setLayoutCount = 1;
    ci.pSetLayouts = &sl;
    ci.pushConstantRangeCount = 1;
    ci.pPushConstantRanges = &range;
    VkPipelineLayout l = VK_NULL_HANDLE;
    VK_RETURN_IF_ERROR(vkCreatePipelineLayout(dev, &ci, nullptr, &l));
    r.layout_ = PipelineLayout(dev, l);
  }

  // Render pass: four colour targets (read back after the pass) and a depth buffer.
  {
    const std::array<VkFormat, 5> formats = {kColorFormat, kTriangleFormat, kBaryFormat, kDepthOutFormat,
                                             kZBufferFormat};
    std::array<VkAttachmentDescription, 5> att{};
    for (size_t i = 0; i < att.size(); ++i) {
      att[i].format = formats[i];
      att[i].samples = VK_SAMPLE_COUNT_1_BIT;
      att[i].loadOp = VK_ATTACHMENT_LOAD_OP_CLEAR;
      att[i].storeOp = i < 4 ? VK_ATTACHMENT_STORE_OP_STORE : VK_ATTACHMENT_STORE_OP_DONT_CARE;
      att[i].stencilLoadOp = VK_ATTACHMENT_LOAD_OP_DONT_CARE;
      att[i].stencilStoreOp = VK_ATTACHMENT_STORE_OP_DONT_CARE;
      att[i].initialLayout = VK_IMAGE_LAYOUT_UNDEFINED;  // cleared every frame
      att[i].finalLayout =
          i < 4 ? VK_IMAGE_LAYOUT_TRANSFER_SRC_OPTIMAL : VK_IMAGE_LAYOUT_DEPTH_STENCIL_ATTACHMENT_OPTIMAL;
    }
    std::array<VkAttachmentReference, 4> color_refs{};
    for (uint32_t i = 0; i < 4; ++i) color_refs[i] = {i, VK_IMAGE_LAYOUT_COLOR_ATTACHMENT_OPTIMAL};
    VkAttachmentReference depth_ref{4, VK_IMAGE_LAYOUT_DEPTH_STENCIL_ATTACHMENT_OPTIMAL};
    VkSubpassDescription sub{};
    sub.pipelineBindPoint = VK_PIPELINE_BIND_POINT_GRAPHICS;
    sub.colorAttachmentCount = 4;
    sub.pColorAttachments = color_refs.data();
    sub.pDepthStencilAttachment = &depth_ref;
    std::array<VkSubpassDependency, 2> deps{};
    // The previous frame's read-back copies finish before this frame's clears overwrite.
    deps[0].srcSubpass = VK_SUBPASS_EXTERNAL;
    deps[0].dstSubpass = 0;
    deps[0].srcStageMask = VK_PIPELINE_STAGE_TRANSFER_BIT;
    deps[0].dstStageMask =
        VK_PIPELINE_STAGE_COLOR_ATTACHMENT_OUTPUT_BIT | VK_PIPELINE_STAGE_EARLY_FRAGMENT_TESTS_BIT;
    deps[0].srcAccessMask = 0;
    deps[0].dstAccessMask = VK_ACCESS_COLOR_ATTACHMENT_WRITE_BIT | VK_ACCESS_DEPTH_STENCIL_ATTACHMENT_WRITE_BIT;
    // The targets' writes are visible to the read-back copies.
    deps[1].srcSubpass = 0;
    deps[1].dstSubpass = VK_SUBPASS_EXTERNAL;
    deps[1].srcStageMask = VK_PIPELINE_STAGE_COLOR_ATTACHMENT_OUTPUT_BIT;
    deps[1].dstStageMask = VK_PIPELINE_STAGE_TRANSFER_BIT;
    deps[1].srcAccessMask = VK_ACCESS_COLOR_ATTACHMENT_WRITE_BIT;
    deps[1].dstAccessMask = VK_ACCESS_TRANSFER_READ_BIT;
    VkRenderPassCreateInfo ci{VK_STRUCTURE_TYPE_RENDER_PASS_CREATE_INFO};
    ci.attachmentCount = static_cast<uint32_t>(att.size());
    ci.pAttachments = att.data();
    ci.subpassCount = 1;
    ci.pSubpasses = &sub;
    ci.dependencyCount = static_cast<uint32_t>(deps.size());
    ci.pDependencies = deps.data();
    VkRenderPass rp = VK_NULL_HANDLE;
    VK_RETURN_IF_ERROR(vkCreateRenderPass(dev, &ci, nullptr, &rp));
    r.render_pass_ = RenderPass(dev, rp);
  }

  // The graphics pipeline; viewport and scissor are dynamic so one pipeline serves every size.
  {
    FX_ASSIGN_OR_RETURN(ShaderModule vs, make_shader(dev, spirv::render_surface_vs));
    FX_ASSIGN_OR_RETURN(ShaderModule fs, make_shader(dev, spirv::render_surface_fs));
    std::array<VkPipelineShaderStageCreateInfo, 2> stages{};
    stages[0] = {VK_STRUCTURE_TYPE_PIPELINE_SHADER_STAGE_CREATE_INFO};
    stages[0].stage = VK_SHADER_STAGE_VERTEX_BIT;
    stages[0].module = vs.get();
    stages[0].pName = "main";
    stages[1] = {VK_STRUCTURE_TYPE_PIPELINE_SHADER_STAGE_CREATE_INFO};
    stages[1].stage = VK_SHADER_STAGE_FRAGMENT_BIT;
    stages[1].module = fs.get();
    stages[1].pName = "main";

    VkVertexInputBindingDescription binding{0, sizeof(CornerVertex), VK_VERTEX_INPUT_RATE_VERTEX};
    const std::array<VkVertexInputAttributeDescription, 4> attrs = {{
        {0, 0, VK_FORMAT_R32G32B32_SFLOAT, offsetof(CornerVertex, position)},
        {1, 0, VK_FORMAT_R32G32B32_SFLOAT, offsetof(CornerVertex, normal)},
        {2, 0, VK_FORMAT_R32G32_SFLOAT, offsetof(CornerVertex, uv)},
        {3, 0, VK_FORMAT_R32G32B32_SFLOAT, offsetof(CornerVertex, albedo)},
    }};
    VkPipelineVertexInputStateCreateInfo vin{VK_STRUCTURE_TYPE_PIPELINE_VERTEX_INPUT_STATE_CREATE_INFO};
    vin.vertexBindingDescriptionCount = 1;
    vin.pVertexBindingDescriptions = &binding;
    vin.vertexAttributeDescriptionCount = static_cast<uint32_t>(attrs.size());
    vin.pVertexAttributeDescriptions = attrs.data();
    VkPipelineInputAssemblyStateCreateInfo ia{VK_STRUCTURE_TYPE_PIPELINE_INPUT_ASSEMBLY_STATE_CREATE_INFO};
    ia.topology = VK_PRIMITIVE_TOPOLOGY_TRIANGLE_LIST;
    VkPipelineViewportStateCreateInfo vp{VK_STRUCTURE_TYPE_PIPELINE_VIEWPORT_STATE_CREATE_INFO};
    vp.viewportCount = 1;
    vp.scissorCount = 1;
    VkPipelineRasterizationStateCreateInfo rs{VK_STRUCTURE_TYPE_PIPELINE_RASTERIZATION_STATE_CREATE_INFO};
    rs.polygonMode = VK_POLYGON_MODE_FILL;
    rs.cullMode = VK_CULL_MODE_NONE;  // open meshes and inner parts are seen from both sides
    rs.frontFace = VK_FRONT_FACE_COUNTER_CLOCKWISE;
    rs.lineWidth = 1.f;
    VkPipelineMultisampleStateCreateInfo ms{VK_STRUCTURE_TYPE_PIPELINE_MULTISAMPLE_STATE_CREATE_INFO};
    ms.rasterizationSamples = VK_SAMPLE_COUNT_1_BIT;  // ids and barycentrics must not be blended
    VkPipelineDepthStencilStateCreateInfo ds{VK_STRUCTURE_TYPE_PIPELINE_DEPTH_STENCIL_STATE_CREATE_INFO};
    ds.depthTestEnable = VK_TRUE;
    ds.depthWriteEnable = VK_TRUE;
    ds.depthCompareOp = VK_COMPARE_OP_LESS;
    std::array<VkPipelineColorBlendAttachmentState, 4> blend{};
    for (auto& b : blend) {
      b.colorWriteMask = VK_COLOR_COMPONENT_R_BIT | VK_COLOR_COMPONENT_G_BIT | VK_COLOR_COMPONENT_B_BIT |
                         VK_COLOR_COMPONENT_A_BIT;
    }
    VkPipelineColorBlendStateCreateInfo cb{VK_STRUCTURE_TYPE_PIPELINE_COLOR_BLEND_STATE_CREATE_INFO};
    cb.attachmentCount = static_cast<uint32_t>(blend.size());
    cb.pAttachments = blend.data();
    const std::array<VkDynamicState, 2> dyn = {VK_DYNAMIC_STATE_VIEWPORT, VK_DYNAMIC_STATE_SCISSOR};
    VkPipelineDynamicStateCreateInfo dy{VK_STRUCTURE_TYPE_PIPELINE_DYNAMIC_STATE_CREATE_INFO};
    dy.dynamicStateCount = static_cast<uint32_t>(dyn.size());
    dy.pDynamicStates = dyn.data();

    VkGraphicsPipelineCreateInfo ci{VK_STRUCTURE_TYPE_GRAPHICS_PIPELINE_CREATE_INFO};
    ci.stageCount = static_cast<uint32_t>(stages.size());
    ci.pStages = stages.data();
    ci.pVertexInputState = &vin;
    ci.pInputAssemblyState = &ia;
    ci.pViewportState = &vp;
    ci.pRasterizationState = &rs;
    ci.pMultisampleState = &ms;
    ci.pDepthStencilState = &ds;
    ci.pColorBlendState = &cb;
    ci.pDynamicState = &dy;
    ci.layout = r.layout_.get();
    ci.renderPass = r.render_pass_.get();
    ci.subpass = 0;
    VkPipeline p = VK_NULL_HANDLE;
    VK_RETURN_IF_ERROR(vkCreateGraphicsPipelines(dev, VK_NULL_HANDLE, 1, &ci, nullptr, &p));
    r.pipeline_ = Pipeline(dev, p);
  }
  {
    VkSamplerCreateInfo ci{VK_STRUCTURE_TYPE_SAMPLER_CREATE_INFO};
    ci.magFilter = VK_FILTER_LINEAR;
    ci.minFilter = VK_FILTER_LINEAR;
    ci.mipmapMode = VK_SAMPLER_MIPMAP_MODE_NEAREST;
    ci.addressModeU = VK_SAMPLER_ADDRESS_MODE_REPEAT;  // UVs outside 0..1 tile, as in most viewers
    ci.addressModeV = VK_SAMPLER_ADDRESS_MODE_REPEAT;
    ci.addressModeW = VK_SAMPLER_ADDRESS_MODE_REPEAT;
    ci.maxLod = 0.f;
    VkSampler s = VK_NULL_HANDLE;
    VK_RETURN_IF_ERROR(vkCreateSampler(dev, &ci, nullptr, &s));
    r.sampler_ = Sampler(dev, s);
  }
  ImageRGBA8 white{1, 1, {255, 255, 255, 255}};
  FX_ASSIGN_OR_RETURN(Image w, upload_texture(device, white));
  r.white_ = std::move(w);
  return r;
}

Result<GpuMesh> Renderer::upload(const Mesh& mesh, const ImageRGBA8* texture, const RenderOptions& options) const {
  FX_RETURN_IF_ERROR(validate_mesh(mesh, "mesh to render"));
  if (texture && !mesh.has_uv()) return error("a texture was given but the mesh has no texture coordinates");
  const vk::Device& device = *device_;
  const VkDevice dev = device.handle();
  GpuMesh g;
  g.num_triangles_ = mesh.num_faces();

  const MatrixX3f normals = smooth_vertex_normals(mesh);
  const bool colors = !texture && options.use_vertex_colors && mesh.has_colors();
  const size_t corners = static_cast<size_t>(mesh.num_faces()) * 3;
  FX_ASSIGN_OR_RETURN(g.vertices_, HostBuffer::create(device, corners * sizeof(CornerVertex),
                                                      VK_BUFFER_USAGE_VERTEX_BUFFER_BIT));
  auto* out = static_cast<CornerVertex*>(g.vertices_.mapped());
  for (Eigen::Index t = 0; t < mesh.F.rows(); ++t) {
    for (int k = 0; k < 3; ++k) {
      const int v = mesh.F(t, k);
      CornerVertex& c = out[3 * t + k];
      for (int d = 0; d < 3; ++d) {
        c.position[d] = mesh.V(v, d);
        c.normal[d] = normals(v, d);
        c.albedo[d] = texture ? 1.f : colors ? mesh.C(v, d) : options.skin[d];
      }
      c.uv[0] = texture ? mesh.UV(mesh.FUV(t, k), 0) : 0.f;
      c.uv[1] = texture ? mesh.UV(mesh.FUV(t, k), 1) : 0.f;
    }
  }

  if (texture) {
    FX_ASSIGN_OR_RETURN(Image tex, upload_texture(device, *texture));
    g.texture_ = std::move(tex);
  }
  {
    VkDescriptorPoolSize size{VK_DESCRIPTOR_TYPE_COMBINED_IMAGE_SAMPLER, 1};
    VkDescriptorPoolCreateInfo ci{VK_STRUCTURE_TYPE_DESCRIPTOR_POOL_CREATE_INFO};
    ci.maxSets = 1;
    ci.poolSizeCount = 1;
    ci.pPoolSizes = &size;
    VkDescriptorPool p = VK_NULL_HANDLE;
    VK_RETURN_IF_ERROR(vkCreateDescriptorPool(dev, &ci, nullptr, &p));
    g.pool_ = DescriptorPool(dev, p);
    VkDescriptorSetLayout sl = set_layout_.get();
    VkDescriptorSetAllocateInfo ai{VK_STRUCTURE_TYPE_DESCRIPTOR_SET_ALLOCATE_INFO};
    ai.descriptorPool = p;
    ai.descriptorSetCount = 1;
    ai.pSetLayouts = &sl;
    VK_RETURN_IF_ERROR(vkAllocateDescriptorSets(dev, &ai, &g.set_));
    VkDescriptorImageInfo info{sampler_.get(), g.texture_ ? g.texture_->view() : white_->view(),
                               VK_IMAGE_LAYOUT_SHADER_READ_ONLY_OPTIMAL};
    VkWriteDescriptorSet w{VK_STRUCTURE_TYPE_WRITE_DESCRIPTOR_SET};
    w.dstSet = g.set_;
    w.dstBinding = 0;
    w.descriptorCount = 1;
    w.descriptorType = VK_DESCRIPTOR_TYPE_COMBINED_IMAGE_SAMPLER;
    w.pImageInfo = &info;
    vkUpdateDescriptorSets(dev, 1, &w, 0, nullptr);
  }
  return g;
}

Status Renderer::ensure_targets(int width, int height) {
  if (targets_ && targets_->width == width && targets_->height == height) return ok_status();
  targets_.reset();  // free the old size first
  const vk::Device& device = *device_;
  auto t = std::make_unique<Targets>();
  t->width = width;
  t->height = height;
  const auto w = static_cast<uint32_t>(width), h = static_cast<uint32_t>(height);
  const VkImageUsageFlags color_usage = VK_IMAGE_USAGE_COLOR_ATTACHMENT_BIT | VK_IMAGE_USAGE_TRANSFER_SRC_BIT;
  FX_ASSIGN_OR_RETURN(Image color, Image::create(device, kColorFormat, w, h, color_usage, VK_IMAGE_ASPECT_COLOR_BIT));
  FX_ASSIGN_OR_RETURN(Image tri, Image::create(device, kTriangleFormat, w, h, color_usage, VK_IMAGE_ASPECT_COLOR_BIT));
  FX_ASSIGN_OR_RETURN(Image bary, Image::create(device, kBaryFormat, w, h, color_usage, VK_IMAGE_ASPECT_COLOR_BIT));
  FX_ASSIGN_OR_RETURN(Image depth, Image::create(device, kDepthOutFormat, w, h, color_usage, VK_IMAGE_ASPECT_COLOR_BIT));
  FX_ASSIGN_OR_RETURN(Image zb, Image::create(device, kZBufferFormat, w, h, VK_IMAGE_USAGE_DEPTH_STENCIL_ATTACHMENT_BIT,
                                              VK_IMAGE_ASPECT_DEPTH_BIT));
  t->color = std::move(color);
  t->triangle = std::move(tri);
  t->bary = std::move(bary);
  t->depth = std::move(depth);
  t->zbuffer = std::move(zb);

  const std::array<VkImageView, 5> views = {t->color->view(), t->triangle->view(), t->bary->view(),
                                            t->depth->view(), t->zbuffer->view()};
  VkFramebufferCreateInfo ci{VK_STRUCTURE_TYPE_FRAMEBUFFER_CREATE_INFO};
  ci.renderPass = render_pass_.get();
  ci.attachmentCount = static_cast<uint32_t>(views.size());
  ci.pAttachments = views.data();
  ci.width = w;
  ci.height = h;
  ci.layers = 1;
  VkFramebuffer fb = VK_NULL_HANDLE;
  VK_RETURN_IF_ERROR(vkCreateFramebuffer(device.handle(), &ci, nullptr, &fb));
  t->framebuffer = Framebuffer(device.handle(), fb);

  VkDeviceSize total = 0;
  for (VkDeviceSize b : kTargetBytes) total += b * w * h;
  FX_ASSIGN_OR_RETURN(HostBuffer rb, HostBuffer::create(device, total, VK_BUFFER_USAGE_TRANSFER_DST_BIT));
  t->readback = std::move(rb);
  targets_ = std::move(t);
  return ok_status();
}

Result<RenderImages> Renderer::render(const GpuMesh& mesh, const Camera& camera, const RenderOptions& options) {
  FX_RETURN_IF_ERROR(camera.validate());
  FX_RETURN_IF_ERROR(ensure_targets(camera.width, camera.height));
  const Targets& t = *targets_;
  const auto w = static_cast<uint32_t>(camera.width), h = static_cast<uint32_t>(camera.height);

  PushConstants pc{};
  const Eigen::Matrix4f camera_from_model = (camera.camera_from_world * options.model).matrix();
  const Eigen::Matrix4f clip_from_model = camera.clip_from_camera() * camera_from_model;
  std::memcpy(pc.clip_from_model, clip_from_model.data(), sizeof(pc.clip_from_model));
  std::memcpy(pc.camera_from_model, camera_from_model.data(), sizeof(pc.camera_from_model));

  std::array<VkClearValue, 5> clears{};
  for (int k = 0; k < 3; ++k) clears[0].color.float32[k] = options.background[k];
  clears[0].color.float32[3] = 0.f;
  clears[1].color.int32[0] = -1;
  clears[3].color.float32[0] = std::numeric_limits<float>::infinity();
  clears[4].depthStencil = {1.f, 0};

  const std::array<const Image*, 4> images = {&*t.color, &*t.triangle, &*t.bary, &*t.depth};
  FX_RETURN_IF_ERROR(device_->run_commands([&](VkCommandBuffer cb) {
    VkRenderPassBeginInfo bi{VK_STRUCTURE_TYPE_RENDER_PASS_BEGIN_INFO};
    bi.renderPass = render_pass_.get();
    bi.framebuffer = t.framebuffer.get();
    bi.renderArea = {{0, 0}, {w, h}};
    bi.clearValueCount = static_cast<uint32_t>(clears.size());
    bi.pClearValues = clears.data();
    vkCmdBeginRenderPass(cb, &bi, VK_SUBPASS_CONTENTS_INLINE);
    VkViewport viewport{0.f, 0.f, static_cast<float>(w), static_cast<float>(h), 0.f, 1.f};
    VkRect2D scissor{{0, 0}, {w, h}};
    vkCmdSetViewport(cb, 0, 1, &viewport);
    vkCmdSetScissor(cb, 0, 1, &scissor);
    if (mesh.num_triangles_ > 0) {
      vkCmdBindPipeline(cb, VK_PIPELINE_BIND_POINT_GRAPHICS, pipeline_.get());
      vkCmdBindDescriptorSets(cb, VK_PIPELINE_BIND_POINT_GRAPHICS, layout_.get(), 0, 1, &mesh.set_, 0, nullptr);
      vkCmdPushConstants(cb, layout_.get(), VK_SHADER_STAGE_VERTEX_BIT, 0, sizeof(pc), &pc);
      VkBuffer vb = mesh.vertices_.handle();
      VkDeviceSize offset = 0;
      vkCmdBindVertexBuffers(cb, 0, 1, &vb, &offset);
      vkCmdDraw(cb, static_cast<uint32_t>(mesh.num_triangles_ * 3), 1, 0, 0);
    }
    vkCmdEndRenderPass(cb);

    VkDeviceSize at = 0;
    for (size_t i = 0; i < images.size(); ++i) {
      VkBufferImageCopy region{};
      region.bufferOffset = at;
      region.imageSubresource = {VK_IMAGE_ASPECT_COLOR_BIT, 0, 0, 1};
      region.imageExtent = {w, h, 1};
      vkCmdCopyImageToBuffer(cb, images[i]->handle(), VK_IMAGE_LAYOUT_TRANSFER_SRC_OPTIMAL, t.readback->handle(), 1,
                             &region);
      at += kTargetBytes[i] * w * h;
    }
    VkMemoryBarrier mb{VK_STRUCTURE_TYPE_MEMORY_BARRIER};
    mb.srcAccessMask = VK_ACCESS_TRANSFER_WRITE_BIT;
    mb.dstAccessMask = VK_ACCESS_HOST_READ_BIT;
    vkCmdPipelineBarrier(cb, VK_PIPELINE_STAGE_TRANSFER_BIT, VK_PIPELINE_STAGE_HOST_BIT, 0, 1, &mb, 0, nullptr, 0,
                         nullptr);
  }));

  RenderImages out;
  out.width = camera.width;
  out.height = camera.height;
  const size_t n = static_cast<size_t>(w) * h;
  const auto* src = static_cast<const uint8_t*>(t.readback->mapped());
  out.rgba.assign(src, src + 4 * n);
  src += 4 * n;
  out.triangle.resize(n);
  std::memcpy(out.triangle.data(), src, 4 * n);
  src += 4 * n;
  out.bary.resize(2 * n);
  std::memcpy(out.bary.data(), src, 8 * n);
  src += 8 * n;
  out.depth.resize(n);
  std::memcpy(out.depth.data(), src, 4 * n);
  return out;
}

Result<RenderImages> Renderer::render(const Mesh& mesh, const Camera& camera, const RenderOptions& options,
                                      const ImageRGBA8* texture) {
  FX_ASSIGN_OR_RETURN(GpuMesh g, upload(mesh, texture, options));
  return render(g, camera, options);
}

}  // namespace facexfer::render
