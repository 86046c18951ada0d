#pragma once
// Everything is built with -fvisibility=hidden; what the engine offers to the
// CLI and to plugins is marked SENSE_API (default visibility, so that vtables,
// typeinfo and exceptions are shared across shared-object boundaries).
#define SENSE_API __attribute__((visibility("default")))
