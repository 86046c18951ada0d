#pragma once
// SENSE_REGISTER_PLUGIN(Class, kind, "name", "version", "summary") exports a
// plugin from its shared library: the ABI struct `sense_plugin_info` and the
// factory `sense_plugin_create` (Boost.DLL aliases). Use it once per .so, in
// one translation unit, at global scope.
#include <sense/plugin/abi.hpp>
#include <sense/plugin/plugin.hpp>

#include <boost/dll/alias.hpp>

#include <memory>

namespace sense::detail {
using PluginFactory = std::unique_ptr<Plugin>();
}

#define SENSE_REGISTER_PLUGIN(CLASS, KIND, NAME, VERSION, SUMMARY)                                                   \
  namespace sense_plugin_registration {                                                                              \
  const ::sense_plugin_info info = {SENSE_PLUGIN_ABI_VERSION, static_cast<std::uint32_t>(::sense::PluginKind::KIND), \
                                    NAME, VERSION, SUMMARY};                                                         \
  std::unique_ptr<::sense::Plugin> create() { return std::make_unique<CLASS>(); }                                    \
  }                                                                                                                  \
  BOOST_DLL_ALIAS(sense_plugin_registration::info, sense_plugin_info)                                                \
  BOOST_DLL_ALIAS(sense_plugin_registration::create, sense_plugin_create)
