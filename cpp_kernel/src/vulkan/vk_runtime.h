// Vulkan compute layer: the loader opened at run time, device listing, and
// the few objects a compute job needs (buffers, pipeline, submission).
//
// Nothing here links libvulkan: the loader is dlopen'ed on first use and every
// entry point is fetched through vkGetInstanceProcAddr / vkGetDeviceProcAddr,
// so the module imports and the CPU code runs where Vulkan is absent.
// FASTLERP_VULKAN_LOADER=/path/to/libvulkan.so names the loader to open
// instead of the system's (a path that does not exist simulates no loader).
//
// All state is process-wide and guarded by one mutex; with_device() is the
// only way in to a logical device. Callers release the GIL before calling.
#pragma once

#ifndef VK_NO_PROTOTYPES
#define VK_NO_PROTOTYPES
#endif
#include <vulkan/vulkan.h>

#include <cstdint>
#include <deque>
#include <map>
#include <memory>
#include <mutex>
#include <stdexcept>
#include <string>
#include <vector>

namespace fastlerp::vk {

// ---- errors ---------------------------------------------------------------

enum class ErrorKind {
  Unavailable,  // no loader, no driver, no device, no compute queue
  DeviceLost,   // VK_ERROR_DEVICE_LOST: the logical device is recreated on next use
  Timeout,      // a fence did not signal in time; the work is kept until it ends
  Limit,        // a request exceeds a device limit or its memory
  Failure,      // any other VkResult error
};

struct Error : std::runtime_error {
  ErrorKind kind;
  Error(ErrorKind k, const std::string &what) : std::runtime_error(what), kind(k) {}
};

// The enumerant's name, e.g. "VK_ERROR_DEVICE_LOST".
const char *result_name(VkResult result);

// ---- entry points ----------------------------------------------------------

#define FL_VK_INSTANCE_FUNCTIONS(X)           \
  X(vkDestroyInstance)                        \
  X(vkEnumeratePhysicalDevices)               \
  X(vkGetPhysicalDeviceProperties)            \
  X(vkGetPhysicalDeviceQueueFamilyProperties) \
  X(vkGetPhysicalDeviceMemoryProperties)      \
  X(vkCreateDevice)                           \
  X(vkGetDeviceProcAddr)

#define FL_VK_DEVICE_FUNCTIONS(X)  \
  X(vkDestroyDevice)               \
  X(vkGetDeviceQueue)              \
  X(vkDeviceWaitIdle)              \
  X(vkCreateBuffer)                \
  X(vkDestroyBuffer)               \
  X(vkGetBufferMemoryRequirements) \
  X(vkAllocateMemory)              \
  X(vkFreeMemory)                  \
  X(vkBindBufferMemory)            \
  X(vkMapMemory)                   \
  X(vkUnmapMemory)                 \
  X(vkCreateShaderModule)          \
  X(vkDestroyShaderModule)         \
  X(vkCreateDescriptorSetLayout)   \
  X(vkDestroyDescriptorSetLayout)  \
  X(vkCreatePipelineLayout)        \
  X(vkDestroyPipelineLayout)       \
  X(vkCreateComputePipelines)      \
  X(vkDestroyPipeline)             \
  X(vkCreateDescriptorPool)        \
  X(vkDestroyDescriptorPool)       \
  X(vkAllocateDescriptorSets)      \
  X(vkUpdateDescriptorSets)        \
  X(vkCreateCommandPool)           \
  X(vkDestroyCommandPool)          \
  X(vkAllocateCommandBuffers)      \
  X(vkFreeCommandBuffers)          \
  X(vkBeginCommandBuffer)          \
  X(vkEndCommandBuffer)            \
  X(vkCmdBindPipeline)             \
  X(vkCmdBindDescriptorSets)       \
  X(vkCmdPushConstants)            \
  X(vkCmdDispatch)                 \
  X(vkCmdPipelineBarrier)          \
  X(vkCmdCopyBuffer)               \
  X(vkCmdFillBuffer)               \
  X(vkCreateFence)                 \
  X(vkDestroyFence)                \
  X(vkResetFences)                 \
  X(vkWaitForFences)               \
  X(vkQueueSubmit)

#define FL_VK_DECLARE(name) PFN_##name name = nullptr;
struct InstanceFunctions {
  FL_VK_INSTANCE_FUNCTIONS(FL_VK_DECLARE)
};
struct DeviceFunctions {
  FL_VK_DEVICE_FUNCTIONS(FL_VK_DECLARE)
};
#undef FL_VK_DECLARE

// ---- the loader and the devices it lists ------------------------------------

// What the process found when it first looked for Vulkan.
struct RuntimeStatus {
  bool loader_found;
  std::string loader;  // the library opened, or the names tried
  bool instance_created;
  uint32_t instance_api_version;
  std::string problem;  // why there is no device to use; empty when there are devices
};

// One physical device, in the loader's enumeration order (index).
struct DeviceInfo {
  uint32_t index;
  std::string name;
  VkPhysicalDeviceType type;
  uint32_t vendor_id;
  uint32_t device_id;
  uint32_t api_version;
  uint32_t driver_version;
  bool has_compute_queue;
  uint32_t compute_queue_family;
  uint64_t max_storage_buffer_range;
  uint32_t max_compute_workgroup_invocations;
  uint32_t max_compute_workgroup_count_x;
  uint32_t max_compute_workgroup_count_y;
  uint32_t max_compute_workgroup_count_z;
  uint32_t max_push_constants_size;
  uint64_t device_local_heap_bytes;  // the largest device-local heap
};

// Opens the loader and lists the devices on the first call; cached after.
RuntimeStatus runtime_status();
std::vector<DeviceInfo> list_devices();

// Destroys every device and the instance (atexit); the next call starts over.
void shutdown();

// A process-wide unique, non-zero id (devices' generations, resident keys, jobs).
uint64_t unique_id();

// ---- compute objects --------------------------------------------------------

struct Buffer {
  VkBuffer buffer;
  VkDeviceMemory memory;
  VkDeviceSize size;
  void *mapped;  // host-visible and coherent, mapped for the buffer's life; else null
};

struct Device;

// Buffers that outlive one submission (an uploaded scene), freed with the set.
struct BufferSet {
  Device *device = nullptr;
  std::vector<Buffer> buffers;
  explicit BufferSet(Device &d) : device(&d) {}
  BufferSet(const BufferSet &) = delete;
  BufferSet &operator=(const BufferSet &) = delete;
  ~BufferSet();
};

struct Pipeline {
  const uint32_t *spirv;  // the cache key
  VkShaderModule module;
  VkDescriptorSetLayout set_layout;
  VkPipelineLayout layout;
  VkPipeline pipeline;
  uint32_t storage_buffer_count;  // bindings 0..count-1 of set 0
  uint32_t push_constant_bytes;
  mutable bool dispatched = false;  // a dispatch was submitted (the driver has compiled it)
};

// The resources of a submission (or of a sequence of them, one at a time).
// Freed by its destructor, which first waits for the fence, so a Job still
// running must be handed to the Device (see job_submit_and_wait) and never
// dropped.
struct Job {
  Device *device = nullptr;
  std::vector<Buffer> buffers;
  std::vector<std::shared_ptr<BufferSet>> uses;  // kept alive until the job is freed
  VkDescriptorPool descriptor_pool = VK_NULL_HANDLE;
  VkDescriptorSet descriptor_set = VK_NULL_HANDLE;
  VkCommandBuffer command_buffer = VK_NULL_HANDLE;
  VkFence fence = VK_NULL_HANDLE;
  bool recording = false;
  bool submitted = false;  // the fence belongs to a submission not yet waited for
  explicit Job(Device &d) : device(&d) {}
  Job(const Job &) = delete;
  Job &operator=(const Job &) = delete;
  ~Job();
};

struct Device {
  DeviceInfo info;
  VkPhysicalDevice physical = VK_NULL_HANDLE;
  VkPhysicalDeviceMemoryProperties memory{};
  VkDevice device = VK_NULL_HANDLE;
  VkQueue queue = VK_NULL_HANDLE;
  VkCommandPool command_pool = VK_NULL_HANDLE;
  DeviceFunctions fn;
  uint64_t generation = 0;                        // unique_id() of this logical device
  std::deque<Pipeline> pipelines;                 // a deque: references stay valid as it grows
  std::vector<std::unique_ptr<Job>> timed_out;    // still running after their wait ran out
  std::map<uint64_t, std::unique_ptr<Job>> jobs;  // jobs kept between calls (renders), by id
  std::map<uint64_t, std::shared_ptr<BufferSet>> resident;  // uploads kept (scenes), by key
  bool simulate_device_lost = false;        // test hook: the next wait reports a loss
  VkDeviceSize storage_range_override = 0;  // test hook: a smaller maxStorageBufferRange
  // Test hook: renders plan their dispatches as on a hardware device, with these
  // paths in flight, paths of the first dispatch and at most max_paths per dispatch.
  struct {
    uint64_t in_flight = 0, first_paths = 0, max_paths = 0;
  } hardware_plan;
};

// Runs f(Device &) on device `index` under the process lock, creating the
// logical device on first use. A device loss destroys it before rethrowing,
// so the next call gets a fresh one. Throws std::invalid_argument for a bad
// index and Error(Unavailable) when there is no such device to use.
template <typename F>
auto with_device(uint32_t index, F &&f) -> decltype(f(std::declval<Device &>()));

// Throws Error(Limit) unless a storage buffer of `bytes` fits the device
// (maxStorageBufferRange when bound whole, then its memory heap).
void check_buffer_size(const Device &dev, VkDeviceSize bytes, bool storage, const char *what);

// Throws Error(Limit) unless `bytes` of device-local buffers fit its heap.
void check_device_local_size(const Device &dev, VkDeviceSize bytes, const char *what);

// The device's maxStorageBufferRange (or the test hook's smaller value).
VkDeviceSize max_storage_range(const Device &dev);

// A buffer of `bytes` in device-local memory (device_local) or in host-visible
// coherent memory, mapped when host-visible; `what` names it in errors.
Buffer create_buffer(Device &dev, VkDeviceSize bytes, VkBufferUsageFlags usage, bool device_local,
                     const char *what);
void destroy_buffer(Device &dev, Buffer &b);

// Adds a host-visible, coherent storage buffer of `bytes` to the job (bound at
// the next binding) and returns its mapping; `what` names it in errors.
void *job_add_buffer(Job &job, VkDeviceSize bytes, const char *what);

// The job's descriptor set for the pipeline: buffers[i] at binding i.
void job_bind(Job &job, const Pipeline &pipeline, const std::vector<VkBuffer> &buffers);

// Begins (again) the job's command buffer; with a pipeline, binds it and the
// job's descriptor set.
void job_record(Job &job, const Pipeline *pipeline);

// Records a copy, a fill with zeros, and a barrier that orders every earlier
// compute and transfer write before every later read or write.
void job_copy(Job &job, VkBuffer src, VkBuffer dst, VkDeviceSize src_offset,
              VkDeviceSize dst_offset, VkDeviceSize bytes);
void job_fill_zero(Job &job, VkBuffer buffer);
void job_barrier(Job &job);

// Ends the command buffer (with a barrier making writes visible to the host)
// and submits it. One submission at a time: wait before submitting again.
void job_submit(Job &job);

// Waits up to timeout_s for the last submission; false if it is still
// running. Throws Error(DeviceLost) on a loss.
bool job_wait(Job &job, double timeout_s);

// The cached pipeline of this SPIR-V: one set of `storage_buffers` storage
// buffers at bindings 0.., and `push_constant_bytes` of push constants.
const Pipeline &device_pipeline(Device &dev, const uint32_t *spirv, size_t spirv_bytes,
                                uint32_t storage_buffers, uint32_t push_constant_bytes);

// Begins the job's command buffer with the pipeline bound and its set made of
// job.buffers[0 .. pipeline.storage_buffer_count).
void job_begin(Job &job, const Pipeline &pipeline);

// Records one dispatch of groups_x * groups_y * groups_z workgroups with these push constants.
void job_dispatch(Job &job, const Pipeline &pipeline, const void *push, uint32_t groups_x,
                  uint32_t groups_y = 1, uint32_t groups_z = 1);

// Submits, then waits up to timeout_s for the results to be visible in the
// mapped buffers. On timeout the job moves into dev.timed_out (job becomes
// null) and Error(Timeout) is thrown; a loss throws Error(DeviceLost).
void job_submit_and_wait(std::unique_ptr<Job> &job, double timeout_s);

// Moves a job whose wait ran out into dev.timed_out and throws Error(Timeout).
[[noreturn]] void job_timed_out(std::unique_ptr<Job> &job, double timeout_s);

// Drops the resident uploads of `key` on every open device (a scene freed);
// opens no Vulkan library.
void release_resident(uint64_t key);

// Frees dev.jobs[id] of device `index` if that device is still open as
// `generation` (else it went with the device).
void release_job(uint32_t index, uint64_t generation, uint64_t id);

// ---- implementation of the template ----------------------------------------

std::mutex &runtime_mutex();
Device &acquire_device(uint32_t index);  // with runtime_mutex held
void destroy_device(uint32_t index);     // with runtime_mutex held

template <typename F>
auto with_device(uint32_t index, F &&f) -> decltype(f(std::declval<Device &>())) {
  std::lock_guard<std::mutex> lock(runtime_mutex());
  Device &dev = acquire_device(index);
  try {
    return f(dev);
  } catch (const Error &e) {
    if (e.kind == ErrorKind::DeviceLost) destroy_device(index);
    throw;
  }
}

}  // namespace fastlerp::vk
