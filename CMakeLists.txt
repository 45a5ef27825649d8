cmake_minimum_required(VERSION 3.18)
project(ffct LANGUAGES NONE)
install(DIRECTORY urdf/ DESTINATION ffct/urdf FILES_MATCHING PATTERN "*.urdf" PATTERN "README.md")
