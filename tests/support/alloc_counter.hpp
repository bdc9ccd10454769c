#pragma once
// Counts heap allocations for the "the step never allocates" tests. Linking this object
// replaces the C allocation functions (malloc, calloc, realloc, memalign, aligned_alloc,
// posix_memalign), so it sees allocations made by C libraries (SUNDIALS, FFTW's aligned
// scratch buffers) as well as C++'s operator new, which libstdc++ implements with malloc.
// Under AddressSanitizer, which owns malloc itself, nothing is replaced and available() is
// false; tests then skip.

namespace cdlab::test {

/// Allocations made since the program started (monotonic; take differences).
long allocation_count();
/// False when the counter is compiled out (AddressSanitizer).
bool allocation_counting_available();

}  // namespace cdlab::test
