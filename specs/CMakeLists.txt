# Specification plugins (DESIGN.md 5; docs/specs.md).
sense_add_plugin(spec safety safety.cpp)
sense_add_plugin(spec reach reach.cpp)
sense_add_plugin(spec persistence persistence.cpp)
sense_add_plugin(spec recurrence recurrence.cpp)
sense_add_plugin(spec generalized_recurrence generalized_recurrence.cpp)
