#pragma once
// Start-up: large allocations on transparent huge pages (apps/huge_pages.cpp).
namespace weft::cli {
// If glibc's malloc has not been told to use huge pages (GLIBC_TUNABLES glibc.malloc.hugetlb),
// and WEFT_HUGE_PAGES is not 0, runs this executable again with the same arguments and the
// tunable set; returns only where that is not needed or not possible.
void ask_for_huge_pages(char** argv);
}  // namespace weft::cli
