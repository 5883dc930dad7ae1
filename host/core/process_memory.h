// How a facexfer process (the CLI, the benches) asks for its memory. A run allocates and frees
// buffers of tens of MB (meshes, 57 shapes, packed fields, the GLB's bytes), and on virtual
// machines memory touched for the first time is slow: on the 2-core VM of bench/README.md about
// 12 us per 4 KiB page, so 100 MB of fresh buffers cost 0.3 s, as long as the mapping.
#pragma once

#include <string>

namespace facexfer {

// Call first thing in main(), with main's argv. Two settings:
//  - glibc keeps freed memory in its heap (mallopt: no mmap per large buffer, no trimming), so a
//    buffer freed by one stage serves the next without page faults (a command is short-lived);
//  - where the kernel gives transparent huge pages on request (THP "madvise"), the process
//    re-executes itself once with GLIBC_TUNABLES=glibc.malloc.hugetlb=1, so that malloc asks for
//    2 MiB pages: one fault per 2 MiB instead of 512. A tunable is read only at start-up, hence
//    the exec; if it fails, the run goes on as it is. FACEXFER_NO_HUGE_PAGES=1 turns it off, and
//    a GLIBC_TUNABLES that names glibc.malloc.hugetlb already is left as the user set it. Not
//    under valgrind, which does not follow an exec unless told to.
// Returns only in the process that runs the command.
void tune_process_memory(char** argv);

// A shell prefix that starts another program (Blender, in the peer bench) with the
// GLIBC_TUNABLES this process was started with, before tune_process_memory added its own:
// "env -u GLIBC_TUNABLES " or "env GLIBC_TUNABLES='...' "; empty when nothing was added.
std::string original_tunables_prefix();

}  // namespace facexfer
