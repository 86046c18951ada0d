# Construction-rule plugins (DESIGN.md 4; docs/rules.md).
sense_add_plugin(rule prolonged prolonged.cpp)
sense_add_plugin(rule time_varying time_varying.cpp)
sense_add_plugin(rule information information.cpp)
