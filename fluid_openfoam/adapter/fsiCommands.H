/*---------------------------------------------------------------------------*\
    fsiCommands: the words of the coupler link, the adapter's one place for them.

    The coupler's list is fluid_openfoam/commands.py (with the call each word
    stands for); tests/test_fluid_commands.py checks that the two agree.
\*---------------------------------------------------------------------------*/

#ifndef fsiCommands_H
#define fsiCommands_H

namespace Foam
{
namespace fsi
{

//- Sent in CONNECT: the coupler refuses a library that speaks another version
constexpr int protocolVersion = 3;

namespace command
{
    // coupler -> adapter: one per contract call, each answered at once
    constexpr const char* SAVE = "SAVE";
    constexpr const char* RESTORE = "RESTORE";
    constexpr const char* SOLVE = "SOLVE";
    constexpr const char* ACCEPT = "ACCEPT";
    constexpr const char* FINISH = "FINISH";
    constexpr const char* ABORT = "ABORT";
    constexpr const char* POSITIONS = "POSITIONS";
    constexpr const char* EXCHANGE = "EXCHANGE";

    // adapter -> coupler
    constexpr const char* CONNECT = "CONNECT";  // first frame: version, the run's token
    constexpr const char* HELLO = "HELLO";
    constexpr const char* PATCH = "PATCH";
    constexpr const char* FORCES = "FORCES";
    constexpr const char* OK = "OK";
    constexpr const char* BYE = "BYE";
    constexpr const char* ERROR = "ERROR";
}

} // End namespace fsi
} // End namespace Foam

#endif
