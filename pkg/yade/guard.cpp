// SPDX-License-Identifier: MIT
// Load guard of polyell's YADE plugin. yade dlopens every lib*.so under its libDir at start and
// bails out when one fails to load, so the class libraries (polyell_yade.so, polyell_yade_gl.so)
// are not named lib*.so: this library, which needs nothing of YADE, is what yade loads. It
// compares the GNU build-id of the libyade.so running in this process with the one recorded at
// configure time in polyell_yade.manifest (beside this file) and dlopens the class libraries
// only when they match; otherwise it prints one line and registers nothing, and yade starts as
// if polyell were not installed. (A build-id identifies the exact binary: another build of the
// same yade version may have other class layouts.)
#include <dlfcn.h>
#include <elf.h>
#include <link.h>

#include <cstdio>
#include <cstring>
#include <fstream>
#include <string>

namespace {

// The NT_GNU_BUILD_ID note of a loaded object, as lower-case hex ("" if it has none).
std::string build_id(const dl_phdr_info* info) {
  for (int s = 0; s < info->dlpi_phnum; ++s) {
    const ElfW(Phdr)& ph = info->dlpi_phdr[s];
    if (ph.p_type != PT_NOTE) continue;
    const char* p = reinterpret_cast<const char*>(info->dlpi_addr + ph.p_vaddr);
    const char* end = p + ph.p_memsz;
    while (p + sizeof(ElfW(Nhdr)) <= end) {
      const auto* note = reinterpret_cast<const ElfW(Nhdr)*>(p);
      const char* name = p + sizeof(ElfW(Nhdr));
      const char* desc = name + ((note->n_namesz + 3) & ~3u);
      if (note->n_type == NT_GNU_BUILD_ID && note->n_namesz == 4 && std::memcmp(name, "GNU", 4) == 0) {
        static const char* hex = "0123456789abcdef";
        std::string id;
        for (unsigned k = 0; k < note->n_descsz; ++k) {
          const auto byte = static_cast<unsigned char>(desc[k]);
          id += hex[byte >> 4];
          id += hex[byte & 15];
        }
        return id;
      }
      p = desc + ((note->n_descsz + 3) & ~3u);
    }
  }
  return "";
}

struct Libyade {
  std::string path, id;
};

int find_libyade(dl_phdr_info* info, size_t, void* data) {
  const char* name = info->dlpi_name;
  const std::size_t n = name ? std::strlen(name) : 0;
  constexpr const char* kName = "/libyade.so";
  const std::size_t k = std::strlen(kName);
  if (n < k || std::strcmp(name + n - k, kName) != 0) return 0;
  auto* found = static_cast<Libyade*>(data);
  found->path = name;
  found->id = build_id(info);
  return 1;
}

std::string folder_of_this_library() {
  Dl_info info;
  if (!dladdr(reinterpret_cast<void*>(&folder_of_this_library), &info) || !info.dli_fname) return ".";
  const std::string path = info.dli_fname;
  const auto slash = path.rfind('/');
  return slash == std::string::npos ? "." : path.substr(0, slash);
}

std::string manifest_value(const std::string& manifest, const std::string& key) {
  std::ifstream in(manifest);
  std::string line;
  while (std::getline(in, line))
    if (line.compare(0, key.size() + 1, key + "=") == 0) return line.substr(key.size() + 1);
  return "";
}

void refuse(const std::string& why) {
  std::fprintf(stderr, "polyell: YADE plugin not loaded (no PolyEllipsoid classes): %s\n", why.c_str());
}

__attribute__((constructor)) void load_polyell_plugin() {
  const std::string dir = folder_of_this_library();
  const std::string manifest = dir + "/polyell_yade.manifest";
  const std::string want = manifest_value(manifest, "libyade_build_id");
  if (want.empty()) return refuse("cannot read libyade_build_id from " + manifest);
  Libyade running;
  dl_iterate_phdr(find_libyade, &running);
  if (running.path.empty()) return refuse("no libyade.so in this process");
  if (running.id != want) {
    return refuse("built for libyade build-id " + want + " (yade " +
                  manifest_value(manifest, "yade_version") + "), but " + running.path +
                  " has build-id " + (running.id.empty() ? "<none>" : running.id) +
                  "; rebuild and reinstall polyell against this yade");
  }
  // RTLD_GLOBAL: the display library and YADE's class factory resolve the classes by name.
  if (!dlopen((dir + "/polyell_yade.so").c_str(), RTLD_NOW | RTLD_GLOBAL))
    return refuse(dlerror());
  const std::string gl = dir + "/polyell_yade_gl.so";
  if (std::ifstream(gl).good() && !dlopen(gl.c_str(), RTLD_NOW | RTLD_GLOBAL))
    std::fprintf(stderr, "polyell: display functor Gl1_PolyEllipsoid not loaded: %s\n", dlerror());
}

}  // namespace
