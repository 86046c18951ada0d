# Plant plugins: the dynamics of the case studies (docs/plants.md).
foreach(plant di robot tworobots jet dcdc vehicle inver aircraft)
  sense_add_plugin(plant ${plant} ${plant}.cpp)
endforeach()
