#pragma once
// ANDP_SANITIZER_ALLOCATOR is defined when a sanitizer with its own allocator (ASan, TSan, MSan) is compiled
// in: the tests that count heap allocations then leave malloc and operator new alone and skip themselves.
#if defined(__SANITIZE_ADDRESS__) || defined(__SANITIZE_THREAD__)
#define ANDP_SANITIZER_ALLOCATOR 1
#elif defined(__has_feature)
#if __has_feature(address_sanitizer) || __has_feature(thread_sanitizer) || __has_feature(memory_sanitizer)
#define ANDP_SANITIZER_ALLOCATOR 1
#endif
#endif
