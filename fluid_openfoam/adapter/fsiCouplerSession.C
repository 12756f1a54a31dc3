#include "fsiCouplerSession.H"
#include "fsiCommands.H"
#include "Time.H"
#include "Pstream.H"
#include "OFstream.H"
#include <sstream>

namespace Foam
{
namespace fsi
{

namespace
{

//- "WORD k=v k=v" -> WORD and the k=v pairs
std::string parseCommand(const std::string& s, std::map<std::string, std::string>& args)
{
    std::istringstream is(s);
    std::string word, tok;
    is >> word;
    while (is >> tok)
    {
        const size_t eq = tok.find('=');
        if (eq != std::string::npos) args[tok.substr(0, eq)] = tok.substr(eq + 1);
    }
    return word;
}

bool flag(const std::map<std::string, std::string>& args, const char* key)
{
    auto it = args.find(key);
    return it != args.end() && it->second == "1";
}

} // End anonymous namespace


couplerSession::couplerSession(const fvMesh& mesh)
:
    mesh_(mesh),
    nSteps_(0),
    nRepeats_(0),
    unaccepted_(false),
    savedThisWindow_(false),
    written_(true)
{}


Time& couplerSession::time() const
{
    return const_cast<Time&>(mesh_.time());
}


fvMesh& couplerSession::mesh() const
{
    return const_cast<fvMesh&>(mesh_);
}


void couplerSession::reply(const std::string& text)
{
    if (Pstream::master()) link_.sendText(text);
}


void couplerSession::fail(const std::string& msg)
{
    if (Pstream::master() && link_.connected())
    {
        link_.sendText(std::string(command::ERROR) + " " + msg);
    }
    FatalErrorInFunction << "fsiSocketCoupler: " << msg.c_str() << exit(FatalError);
}


void couplerSession::start(const dictionary& dict)
{
    // The function-object list turns a FatalError in a constructor into a
    // warning and runs on without the object: an uncoupled pimpleFoam. Here
    // every failure of the start (no coupler, a bad patch) ends the solver.
    FatalError.dontThrowExceptions();
    FatalIOError.dontThrowExceptions();
    const std::string address = dict.get<string>("address");
    const scalar timeout = dict.lookupOrDefault<scalar>("timeout", 3600);
    const scalar connectTimeout = dict.lookupOrDefault<scalar>("connectTimeout", 60);
    if (Pstream::master())
    {
        link_.connect(address, connectTimeout, timeout);
        std::ostringstream os;
        os << command::CONNECT << " version=" << protocolVersion
           << " token=" << dict.lookupOrDefault<string>("token", "").c_str();
        link_.sendText(os.str());
    }

    const wordList patches(dict.get<wordList>("patches"));
    const wordList monitors(dict.lookupOrDefault<wordList>("monitorPatches", wordList()));
    const std::string bad = interface::checkPatches(mesh_, patches, monitors);
    if (!bad.empty()) fail(bad);
    if (!dict.found("rho")) fail("keyword 'rho' (fluid density) missing in the function object dictionary");

    interface_.reset
    (
        new interface
        (
            mesh_, patches, dict.get<scalar>("rho"),
            dict.lookupOrDefault<scalar>("nu", -1),
            dict.lookupOrDefault<word>("p", "p"), dict.lookupOrDefault<word>("U", "U"),
            monitors
        )
    );
    sendHello(dict);
    interface_->sendGeometry(link_);

    // While coupled the coupler decides when to stop: a step at t >= endTime
    // could not be repeated.
    time().setEndTime(GREAT);
    prepareOldTimes(mesh_);
    obey();
}


void couplerSession::sendHello(const dictionary& dict)
{
    if (!Pstream::master()) return;
    const wordList& monitors = interface_->monitorNames();
    std::ostringstream os;
    os.precision(17);
    os << command::HELLO << " nProcs=" << Pstream::nProcs()
       << " time=" << time().value() << " deltaT=" << time().deltaTValue()
       << " endTime=" << time().endTime().value()
       << " patches=" << dict.get<wordList>("patches").size()
       << " moving=" << (interface_->moving() ? 1 : 0)
       << " rho=" << dict.get<scalar>("rho") << " nu=" << interface_->nu()
       << " monitors=" << monitors.size();
    forAll(monitors, i) os << " monitor" << i << "=" << monitors[i];
    link_.sendText(os.str());
}


void couplerSession::afterStep()
{
    ++nSteps_;
    std::ostringstream os;
    os.precision(17);
    os << command::FORCES << " time=" << time().value() << " index=" << time().timeIndex();
    reply(os.str());
    interface_->sendForces(link_);
    obey();
}


void couplerSession::obey()
{
    while (true)
    {
        string text;
        if (Pstream::master()) text = link_.recvText();
        Pstream::scatter(text);
        arguments args;
        const std::string word = parseCommand(text, args);

        if (word == command::SOLVE) { solve(); return; }
        if (word == command::FINISH) { finish(); return; }
        if (word == command::ABORT) { abort(); return; }
        if (!answer(word, args))
        {
            fail("unknown command from the coupler: '" + text + "'");
        }
    }
}


bool couplerSession::answer(const std::string& word, const arguments& args)
{
    if (word == command::SAVE) save();
    else if (word == command::RESTORE) restore();
    else if (word == command::ACCEPT) accept(flag(args, "write"));
    else if (word == command::POSITIONS) interface_->sendPositions(link_);
    else if (word == command::EXCHANGE)
    {
        interface_->receiveDisplacements(link_, false);
        interface_->sendForces(link_);
    }
    else return false;
    return true;
}


void couplerSession::save()
{
    if (unaccepted_) fail("SAVE after a step that was not accepted (a checkpoint is a window start)");
    checkpoint_.save(mesh_);
    savedThisWindow_ = true;
    reply(command::OK);
}


void couplerSession::restore()
{
    if (!savedThisWindow_) fail("RESTORE without a SAVE since the last ACCEPT");
    checkpoint_.restore(mesh());
    unaccepted_ = false;
    ++nRepeats_;
    reply(command::OK);
}


void couplerSession::solve()
{
    if (unaccepted_) fail("SOLVE on top of a step that was neither accepted nor restored");
    interface_->receiveDisplacements(link_);
    unaccepted_ = true;
}


void couplerSession::write()
{
    time().writeNow();
    // The fields are on disk (closed files): now the mark that the folder is
    // complete. Every rank marks its own folder (processorN/<time> in parallel).
    OFstream marker(time().timePath()/completeMarker);
    marker.precision(17);
    marker << "time " << time().value() << nl << "index " << time().timeIndex() << nl;
}


void couplerSession::accept(bool write)
{
    if (write) this->write();
    written_ = write || (written_ && !unaccepted_);
    unaccepted_ = false;
    savedThisWindow_ = false;
    reply(command::OK);
}


void couplerSession::finish()
{
    time().setEndTime(time().value());
    std::ostringstream os;
    os << command::BYE << " steps=" << nSteps_ << " repeats=" << nRepeats_;
    reply(os.str());
    if (Pstream::master()) link_.close();
}


void couplerSession::abort()
{
    // The coupler gave up on this window: go back to its start (the end of the
    // last accepted window) and write that state, so nothing accepted is lost.
    if (unaccepted_ && savedThisWindow_)
    {
        checkpoint_.restore(mesh());
        unaccepted_ = false;
    }
    std::ostringstream os;
    os.precision(17);
    os << command::BYE << " aborted";
    if (!unaccepted_)
    {
        if (!written_) write();
        os << " time=" << time().value();
    }
    time().setEndTime(time().value());
    reply(os.str());
    if (Pstream::master()) link_.close();
}

} // End namespace fsi
} // End namespace Foam
